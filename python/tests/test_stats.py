"""granular.stats on numpy arrays: the estimators agree with direct numpy formulas
(docs/physics.md, "Sonine expansion") and accept any strided (N, 3) layout."""
import numpy as np

import granular


def test_sonine_matches_numpy_formula_and_layouts():
    rng = np.random.default_rng(4)
    v = rng.standard_normal((20000, 3)) * 1.3 + 0.2
    st = granular.stats.sonine(v, max_order=3)
    u = v.mean(axis=0)
    T = ((v - u) ** 2).sum(axis=1).mean() / 3
    c2 = ((v - u) ** 2).sum(axis=1) / (2 * T)
    assert np.isclose(st["T"], T, rtol=1e-13)
    # a2 = (4/15)<c^4> - 1 with the sample's own T (the moments estimator).
    assert np.isclose(st["a2_recursion"], 4 / 15 * (c2 ** 2).mean() - 1, rtol=0, atol=1e-12)
    assert abs(st["a1"]) < 1e-12
    # A Fortran-ordered copy and a strided slice give the same numbers.
    wide = np.zeros((20000, 7))
    wide[:, 2:5] = v
    for other in (np.asfortranarray(v), wide[:, 2:5]):
        assert granular.stats.sonine(other, max_order=3)["a2"] == st["a2"]


def test_histogram_and_g_of_c():
    rng = np.random.default_rng(1)
    v = rng.standard_normal((100000, 3))
    h = granular.stats.SpeedHistogram(0.1, 5.0)
    h.add(granular.stats.scaled_speeds(v))
    t = h.table()
    assert h.total == 100000
    # Maxwellian sample: g(c) = 0 within its standard error in the bulk (4 SE per bin).
    bulk = (t["c"] > 0.3) & (t["c"] < 2.0)
    assert (np.abs(t["g"][bulk]) < 4 * t["g_se"][bulk]).mean() > 0.95


def test_correlations_ideal_gas_is_zero():
    rng = np.random.default_rng(2)
    L, n, snapshots = 20.0, 2000, 8
    acc = granular.stats.Correlations(box=L, r_max=8.0)
    for _ in range(snapshots):
        acc.add(rng.uniform(0, L, (n, 3)), rng.standard_normal((n, 3)))
    c = acc.parallel()
    assert acc.snapshots == snapshots and len(c["r"]) == len(c["value"])
    ok = np.isfinite(c["se"]) & (c["se"] > 0)
    # Independent velocities: C(r) = 0. With the SE from 8 snapshots, |C|/SE follows Student's t
    # with 7 degrees of freedom, which exceeds 4 with probability 0.5 %: among ~66 shells, more
    # than 10 % outside 4 SE would be a bias of the estimator (or its SE), not chance.
    assert (np.abs(c["value"][ok]) < 4 * c["se"][ok]).mean() > 0.9


def test_mean_and_se():
    e = granular.stats.mean_and_se([1.0, 2.0, 3.0, 4.0])
    assert e["value"] == 2.5 and e["samples"] == 4
    assert np.isclose(e["se"], np.std([1, 2, 3, 4], ddof=1) / 2)
