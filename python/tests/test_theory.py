"""granular.theory against the CLI, bit for bit: the CLI prints the shortest decimal that reads back
to the same double, so float(text) is the CLI's double exactly."""
import numpy as np
import pytest

import granular
from conftest import run_cli


def test_closed_forms_equal_cli_and_vectorise():
    rows = run_cli("theory", "--e", "0:1:0.1")
    e = np.array([float(r["e"]) for r in rows])
    assert np.array_equal(granular.theory.a2_hs(e), [float(r["a2_hs"]) for r in rows])
    assert np.array_equal(granular.theory.a2_mm(e), [float(r["a2_mm"]) for r in rows])
    assert granular.theory.a2_hs(e).shape == e.shape
    # Both vanish at e = 1/sqrt(2) and e = 1 (docs/physics.md, "Closed forms").
    assert granular.theory.a2_hs(1.0) == 0.0
    assert abs(granular.theory.a2_hs(2 ** -0.5)) < 1e-16


@pytest.mark.parametrize("model,order,nonlinear", [("hs", 2, False), ("hs", 4, True), ("mm", 3, True)])
def test_steady_equals_cli(model, order, nonlinear):
    args = ["theory", "--model", model, "--order", str(order), "--e", "0.1,0.5,0.9,1"]
    if nonlinear:
        args.append("--nonlinear")
    for row in run_cli(*args):
        got = granular.theory.steady(model=model, order=order, e=float(row["e"]), nonlinear=nonlinear)
        assert got["status"] == row["status"]
        for key in [f"a{k}" for k in range(2, order + 1)] + ["T"]:
            assert got[key] == float(row[key]), key
        closed = "a2_hs" if model == "hs" else "a2_mm"
        assert got[closed] == float(row[closed])


def test_evolve_equals_cli():
    t_end, samples = 5.0, 11
    rows = run_cli("theory", "--model", "hs", "--order", "3", "--nonlinear", "--e", "0.5", "--evolve",
                   "--t-end", str(t_end), "--samples", str(samples))
    times = [t_end * i / (samples - 1) for i in range(samples)]
    got = granular.theory.evolve(model="hs", order=3, e=0.5, nonlinear=True, times=times)
    assert np.array_equal(got["t"], [float(r["t"]) for r in rows])
    for key in ["T", "a2", "a3"]:
        assert np.array_equal(got[key], [float(r[key]) for r in rows]), key


def test_bad_input_raises_value_error_with_cli_message():
    with pytest.raises(ValueError, match="e = 1.5 is outside"):
        granular.theory.steady(e=1.5)
    with pytest.raises(ValueError):
        granular.theory.steady(model="xx")
    with pytest.raises(ValueError, match="order"):
        granular.theory.steady(order=1)
