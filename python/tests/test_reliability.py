"""Issue 32, second pass: the Python module on input and usage it must refuse or survive. Each test
failed before its fix; the ones that crashed the interpreter run their case in a subprocess, so that a
crash is a failed test, not a lost test run. Nothing here races a clock: a test that needs a run in
progress waits until the engine reports itself busy."""
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import granular

md_opts = dict(particles=2000, volume_fraction=0.1, restitution=0.9, forcing=1.0, check_every_event=False)


def run_python(code):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


# Item 1 (and 14): an inf or NaN position wrote outside the cell grid (boxes 21, 23, 25.5, 27) or moved
# g(r) silently (box 20).
@pytest.mark.parametrize("box", [20.0, 21.0, 23.0, 25.5, 27.0])
def test_correlations_refuse_non_finite_positions(box):
    code = f"""
import numpy as np, granular
rng = np.random.default_rng(1)
r = rng.uniform(0, {box}, (500, 3)); v = rng.normal(size=(500, 3))
for bad in (np.inf, np.nan):
    r[17, 1] = bad
    c = granular.stats.Correlations({box}, r_max=8.0)
    try:
        c.add(r, v)
    except ValueError as err:
        assert "position" in str(err) and "finite" in str(err), err
        assert c.snapshots == 0
    else:
        raise SystemExit("no error for a position of " + str(bad))
"""
    p = run_python(code)
    assert p.returncode == 0, p.stderr


def test_correlations_refuse_velocities_without_temperature():
    rng = np.random.default_rng(2)
    r = rng.uniform(0, 21.0, (400, 3))
    # Identical velocities (no temperature) and one NaN component: every bin was NaN, while sonine()
    # refused the same samples.
    for v in (np.full((400, 3), 0.3), np.where(np.arange(1200).reshape(400, 3) == 7, np.nan, 1.0)):
        c = granular.stats.Correlations(21.0, r_max=8.0)
        with pytest.raises(ValueError, match="velocit"):
            c.add(r, v)
        assert c.snapshots == 0
        with pytest.raises(ValueError):
            granular.stats.sonine(v)
    v = rng.normal(size=(400, 3))
    v[3, 2] = np.inf
    with pytest.raises(ValueError, match="finite"):
        granular.stats.Correlations(21.0, r_max=8.0).add(r, v)


def _wait_busy(engine, seconds=60.0):
    """Waits until a call in another thread holds `engine` (its properties then raise 'in use')."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            engine.time
        except RuntimeError as err:
            assert "in use by another thread" in str(err)
            return
        time.sleep(0.005)
    raise AssertionError("the engine never became busy")


def _run_in_thread(call, *args):
    result = {}

    def target():
        try:
            call(*args)
            result["ok"] = True
        except BaseException as exc:  # noqa: B902 - KeyboardInterrupt is the expected outcome
            result["exc"] = exc

    t = threading.Thread(target=target, daemon=True)
    t.start()
    return t, result


# Item 4: snapshot() during run_collisions() gave "state corrupt"; two runs on one engine hung.
@pytest.mark.parametrize("kind", ["md", "dsmc"])
def test_one_engine_refuses_a_second_thread(kind):
    if kind == "md":
        engine = granular.md.Simulation(seed=4, **md_opts)
        other_calls = [engine.snapshot, lambda: engine.run_collisions(10), lambda: engine.run_until(1.0),
                       engine.validate_state, lambda: engine.checkpoint("/nonexistent/x")]
    else:
        engine = granular.dsmc.Gas(particles=20000, seed=4)
        other_calls = [engine.snapshot, lambda: engine.run_until(1.0), lambda: engine.advance_to(1.0)]
    t, result = _run_in_thread(engine.run_until, 1e9)  # hours of work: ends at Ctrl-C below
    _wait_busy(engine)
    for call in other_calls:
        with pytest.raises(RuntimeError, match="in use by another thread"):
            call()
    os.kill(os.getpid(), signal.SIGINT)
    t.join(60)
    assert not t.is_alive() and isinstance(result.get("exc"), KeyboardInterrupt)
    engine.snapshot()  # free again once the call returned
    if kind == "md":
        engine.validate_state()


# Item 5: methods on an object whose __init__ never ran crashed (SIGSEGV, SIGBUS).
def test_uninitialised_objects_raise():
    code = """
import granular
for cls, calls in ((granular.md.Simulation, ["run_collisions(10)", "snapshot()", "time", "validate_state()",
                                             "run_until(1.0)", "checkpoint('x')", "box"]),
                   (granular.dsmc.Gas, ["snapshot()", "run_until(1.0)", "time", "collision_time"])):
    for call in calls:
        obj = cls.__new__(cls)
        try:
            eval("obj." + call)
        except RuntimeError as err:
            assert "not initialised" in str(err), err
        else:
            raise SystemExit(cls.__name__ + "." + call + " did not raise")
obj = granular.md.Simulation.__new__(granular.md.Simulation)
try:
    granular.md.kick_step(obj)
except RuntimeError as err:
    assert "not initialised" in str(err), err
"""
    p = run_python(code)
    assert p.returncode == 0, p.stderr


# Item 7: each call saved and restored the process-wide handler, and the flag was cleared by the first
# call to return: Ctrl-C during two concurrent runs stopped only one, and the last call to end could leave
# the module's handler in place, so that Python never saw Ctrl-C again.
def _python_sees_sigint():
    """Python's own handler is in place: SIGINT raises KeyboardInterrupt in the main thread."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            time.sleep(0.01)
    except KeyboardInterrupt:
        return True
    return False


def test_ctrl_c_stops_every_concurrent_run():
    a = granular.md.Simulation(seed=5, **md_opts)
    b = granular.dsmc.Gas(particles=20000, seed=5)
    ta, ra = _run_in_thread(a.run_until, 1e9)
    tb, rb = _run_in_thread(b.run_until, 1e9 * b.collision_time)
    _wait_busy(a)
    _wait_busy(b)
    os.kill(os.getpid(), signal.SIGINT)
    ta.join(60)
    tb.join(60)
    assert isinstance(ra.get("exc"), KeyboardInterrupt) and isinstance(rb.get("exc"), KeyboardInterrupt)
    assert a.interrupted and b.interrupted
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert _python_sees_sigint()


def test_ctrl_c_after_overlapping_calls_that_end_in_turn():
    # The pattern of examples/density.py: call A starts, call B starts while A runs, A ends first.
    a = granular.md.Simulation(seed=6, **md_opts)
    b = granular.md.Simulation(seed=7, **md_opts)
    collisions = 200_000
    for _ in range(6):  # A must still run when B has started: lengthen A until it does
        ta, ra = _run_in_thread(a.run_collisions, collisions)
        _wait_busy(a)
        tb, rb = _run_in_thread(b.run_until, 1e9)
        _wait_busy(b)
        overlapped = ta.is_alive()
        try:
            a.time
        except RuntimeError:
            overlapped = True
        ta.join(600)
        assert ra.get("ok"), ra
        if overlapped:
            break
        os.kill(os.getpid(), signal.SIGINT)  # B alone: stop it and try a longer A
        tb.join(60)
        collisions *= 4
    else:
        pytest.fail("A never outlasted the start of B")
    # A has ended; B still runs and must still see Ctrl-C.
    assert tb.is_alive()
    os.kill(os.getpid(), signal.SIGINT)
    tb.join(60)
    assert not tb.is_alive() and isinstance(rb.get("exc"), KeyboardInterrupt)
    assert _python_sees_sigint()


# Item 13: speeds >= 1e18 and inf landed in the first bin; an add that raised kept half its counts.
def test_speed_histogram_overflow_and_all_or_nothing():
    h = granular.stats.SpeedHistogram(0.1, 6.0)
    h.add(np.array([0.05, 1e18, 1e19, 1e300, np.inf]))
    assert h.total == 5 and h.overflow == 4 and h.table()["fraction"][0] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="scaled speed"):
        h.add(np.array([0.5, 1.5, np.nan]))
    assert h.total == 5
    assert h.table()["fraction"].sum() + h.overflow / h.total == pytest.approx(1.0)


# Item 15: small statistics.
def test_mean_and_se_refuse_empty_and_survive_huge_values():
    with pytest.raises(ValueError, match="values is empty"):
        granular.stats.mean_and_se([])
    with pytest.raises(ValueError, match="values"):
        granular.stats.mean_and_se([1.0, float("nan"), 2.0])
    for method in ("batch", "naive"):
        r = granular.stats.mean_and_se([1e308, -1e308] * 20, method=method)
        assert abs(r["value"]) < 1e-12 * 1e308 and np.isfinite(r["se"])  # 0 up to the running mean's rounding
    r = granular.stats.mean_and_se([1e308, -1e308] * 20, method="naive")
    assert r["se"] == pytest.approx(1e308 / np.sqrt(39), rel=1e-12)


def test_sonine_refuses_overflow_and_rounding_noise_temperatures():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(1000, 3))
    with pytest.raises(ValueError, match="overflow"):
        granular.stats.sonine(v, temperature=1e-300)
    with pytest.raises(ValueError, match="no thermal spread"):
        granular.stats.sonine(np.tile([0.1, 0.2, 0.3], (10, 1)))
    with pytest.raises(ValueError, match="no thermal spread"):
        granular.stats.scaled_speeds(np.tile([0.1, 0.2, 0.3], (10, 1)))
    assert np.isfinite(granular.stats.sonine(v)["a2"])


# Item 17: wrong-typed keywords raised "RuntimeError: Unable to cast Python instance to C++ type".
@pytest.mark.parametrize("cls,key,value,error", [
    (granular.md.Simulation, "particles", -1, ValueError),
    (granular.md.Simulation, "particles", 2.5, TypeError),
    (granular.md.Simulation, "particles", "500", TypeError),
    (granular.md.Simulation, "particles", None, TypeError),
    (granular.md.Simulation, "seed", 2**64, ValueError),
    (granular.md.Simulation, "restitution", "0.5", TypeError),
    (granular.md.Simulation, "fixed_run_time", float("nan"), TypeError),
    (granular.md.Simulation, "lattice", 3, TypeError),
    (granular.dsmc.Gas, "particles", "500", TypeError),
    (granular.dsmc.Gas, "seed", -3, ValueError),
    (granular.dsmc.Gas, "restitution", None, TypeError),
    (granular.dsmc.Gas, "kernel", 1, TypeError),
])
def test_wrong_typed_keywords_name_the_key(cls, key, value, error):
    opts = dict(particles=500, volume_fraction=0.1) if cls is granular.md.Simulation else dict(particles=500)
    opts[key] = value
    with pytest.raises(error, match=f"^{key} = "):
        cls(**opts)


def test_keywords_of_the_right_kinds_still_convert():
    sim = granular.md.Simulation(particles=np.int64(500), volume_fraction=np.float32(0.1), restitution=1,
                                 fixed_run_time=np.bool_(False), seed=2**64 - 1)
    assert sim.volume_fraction == pytest.approx(0.1, rel=1e-6)


# Item 20: /dev/zero was read until memory ran out; a directory was "bad magic".
def test_load_checkpoint_refuses_what_is_not_a_regular_file(tmp_path):
    code = """
import resource, granular
resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))  # the unbounded read fails fast, not the machine
try:
    granular.md.Simulation.load_checkpoint('/dev/zero')
except RuntimeError as err:
    assert "/dev/zero" in str(err) and "not a regular file" in str(err), err
else:
    raise SystemExit("no error")
"""
    p = run_python(code)
    assert p.returncode == 0, p.stderr
    with pytest.raises(RuntimeError, match="not a regular file"):
        granular.md.Simulation.load_checkpoint(os.fspath(tmp_path))
    with pytest.raises(RuntimeError, match="no such file"):
        granular.md.Simulation.load_checkpoint(os.fspath(tmp_path / "missing"))


# Item 21: granular.load's raw UnicodeDecodeError / OSError and the silent load of a cut-off CSV.
def _result_dir(tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    (d / "run.json").write_text('{"scene": "x"}')
    rows = "\n".join(f"{0.1 * k:.1f},{k}" for k in range(24))
    (d / "table.csv").write_text("# units: e [1], n [1]\ne,n\n" + rows + "\n")
    return d


def test_load_refuses_broken_csv_files_by_path(tmp_path):
    d = _result_dir(tmp_path)
    assert len(granular.load(os.fspath(d)).table) == 24
    text = (d / "table.csv").read_text()
    cut = text[: text.index("\n5,") + 2] if "\n5," in text else text[: text.index("0.5,5") + 3]
    (d / "table.csv").write_text(cut)  # cut off mid-row
    with pytest.raises(ValueError, match="table.csv.*cut off"):
        granular.load(os.fspath(d))
    (d / "table.csv").write_text(text.replace("0.5,5\n", "0.5\n"))  # a short row, newline and all
    with pytest.raises(ValueError, match="table.csv: row 6 has 1 fields"):
        granular.load(os.fspath(d))
    (d / "table.csv").write_bytes(b"e,n\n0.1,\xff\xfe\n")
    with pytest.raises(ValueError, match="table.csv: not UTF-8"):
        granular.load(os.fspath(d))
    (d / "table.csv").unlink()
    (d / "table.csv").mkdir()
    with pytest.raises(ValueError, match="table.csv: not a regular file"):
        granular.load(os.fspath(d))
    (d / "table.csv").rmdir()
    (d / "table.csv").symlink_to(d / "gone.csv")
    with pytest.raises(ValueError, match="table.csv: a dangling symbolic link"):
        granular.load(os.fspath(d))


# Item 28.
def test_reinit_raises():
    sim = granular.md.Simulation(particles=500, volume_fraction=0.1, seed=1)
    with pytest.raises(RuntimeError, match="initialised"):
        sim.__init__(particles=1000, volume_fraction=0.2)
    assert sim.box == granular.md.Simulation(particles=500, volume_fraction=0.1).box
    gas = granular.dsmc.Gas(particles=500)
    with pytest.raises(RuntimeError, match="initialised"):
        gas.__init__(particles=1000)


def test_a2_hs_refuses_a_non_integer_dimension():
    assert granular.theory.a2_hs(0.5, d=2) == granular.theory.a2_hs(0.5, d=2)
    for d in (2.5, 2.0, "3", True):
        with pytest.raises(TypeError, match="^d = "):
            granular.theory.a2_hs(0.5, d=d)
    with pytest.raises(ValueError, match="^d = 0"):
        granular.theory.a2_hs(0.5, d=0)
    assert np.allclose(granular.theory.a2_hs(np.array([0.5, 0.9]), d=3),
                       [granular.theory.a2_hs(0.5), granular.theory.a2_hs(0.9)])


def test_kick_frequency_ratio_is_capped_as_the_cli():
    with pytest.raises(ValueError, match=r"kick_frequency_ratio = 1e\+07 is outside \[1, 1e6\]"):
        granular.md.Simulation(particles=500, volume_fraction=0.1, forcing=1.0, kick_frequency_ratio=1e7)
    sim = granular.md.Simulation(particles=500, volume_fraction=0.1, forcing=1.0, restitution=0.9,
                                 kick_frequency_ratio=1e6)
    with pytest.raises(ValueError, match="kick_frequency_ratio"):
        sim.set_kick_frequency_ratio(2e6)
