"""granular.md.Simulation(threads=T): the re-prediction sweep on T threads,
the same trajectory bit for bit for every T; bad values raise naming the key
(issue 31, items 2 and 5)."""
import os

import numpy as np
import pytest

import granular

KW = dict(particles=4000, volume_fraction=0.2, restitution=0.3, forcing=1.0, seed=11)


def trajectory(threads):
    sim = granular.md.Simulation(threads=threads, **KW)
    assert sim.threads == threads
    sim.run_collisions(20000)
    s = sim.snapshot()
    return s["time"], np.array(s["v"]).copy()


def test_threads_give_the_same_trajectory():
    t1, v1 = trajectory(1)
    for threads in (2, 3):
        t, v = trajectory(threads)
        assert t == t1  # exact: same events, same float operations
        assert np.array_equal(v, v1)


def test_default_is_one_thread():
    assert granular.md.Simulation(**KW).threads == 1


def test_bad_threads_raise_naming_the_key():
    top = 4 * (os.cpu_count() or 1)
    for bad in (0, top + 1):
        with pytest.raises(ValueError, match=r"threads = %d is outside" % bad):
            granular.md.Simulation(threads=bad, **KW)
    with pytest.raises(ValueError, match="threads"):
        granular.md.Simulation(threads=-1, **KW)
    for bad in (1.5, "2", True):
        with pytest.raises(TypeError, match="threads"):
            granular.md.Simulation(threads=bad, **KW)
