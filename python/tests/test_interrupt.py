"""Ctrl-C during a long MD or DSMC call returns control within a second, with KeyboardInterrupt, and
leaves the engine consistent and able to go on."""
import os
import signal
import threading
import time

import pytest

import granular


def test_sigint_during_run_until_returns_control():
    sim = granular.md.Simulation(particles=4000, volume_fraction=0.1, restitution=0.9, forcing=1.0, seed=3,
                                 check_every_event=False)
    # Send SIGINT once the call has started (it releases the GIL, so this thread runs).
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        sim.run_until(1e9)  # hours of work if not interrupted
    waited = time.monotonic() - t0
    timer.join()
    assert waited < 5.0
    assert sim.interrupted and 0 < sim.time < 1e9
    sim.validate_state()
    t = sim.time
    sim.run_until(t + 0.01)  # goes on normally afterwards
    assert sim.time == t + 0.01
    # Python's own SIGINT handler is back in place.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_sigint_during_dsmc_run_until_returns_control():
    gas = granular.dsmc.Gas(particles=20000, restitution=0.5, seed=3)
    # Send SIGINT once the call has started (it releases the GIL, so this thread runs).
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        gas.run_until(1e9 * gas.collision_time)  # days of work if not interrupted
    waited = time.monotonic() - t0
    timer.join()
    assert waited < 5.0
    assert gas.interrupted and 0 < gas.time < 1e9 * gas.collision_time
    t = gas.time
    gas.run_until(t + gas.collision_time)  # goes on normally afterwards
    assert not gas.interrupted and gas.time == t + gas.collision_time
    # The state is consistent: the energy bookkeeping closes to rounding.
    s = gas.snapshot()
    balance = s["initial_kinetic_energy"] + s["energy_injected"] - s["energy_dissipated"]
    scale = s["initial_kinetic_energy"] + s["energy_injected"] + s["energy_dissipated"]
    assert s["particles"] == 20000 and abs(s["kinetic_energy"] - balance) < 1e-9 * scale
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
