"""Ctrl-C during a long MD or DSMC call returns control with KeyboardInterrupt, and leaves the engine
consistent and able to go on.

The SIGINT is sent once the call has put its own handler in place (read back with sigaction), not
after a fixed delay: a timer raced the call's start on a loaded machine (issue 32.1), so that the
signal could reach Python's handler before the call, or the engine before its first event. Nor is
the time the call takes asserted (a wall-clock bound fails under load): the interrupted call would
otherwise run for hours, so its returning at all, short of its end time, is the evidence."""
import ctypes
import os
import signal
import threading

import pytest

import granular

_libc = ctypes.CDLL(None, use_errno=True)


def _sigint_handler():
    """The process's C-level SIGINT handler: sa_handler, the first member of struct sigaction on Linux
    (the buffer is larger than the struct)."""
    buf = ctypes.create_string_buffer(512)
    if _libc.sigaction(signal.SIGINT, None, buf) != 0:
        raise OSError(ctypes.get_errno(), "sigaction")
    return ctypes.c_void_p.from_buffer(buf).value


class _InterruptWhenCaught:
    """A thread that sends SIGINT once the SIGINT handler differs from Python's (the engine call
    installed its own, then released the GIL so that this thread runs)."""

    def __init__(self):
        self._python_handler = _sigint_handler()
        self._done = threading.Event()
        self.sent = False
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._done.is_set():
            if _sigint_handler() != self._python_handler:
                self.sent = True
                os.kill(os.getpid(), signal.SIGINT)
                return
            self._done.wait(0.005)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._done.set()  # never signals a later call
        self._thread.join()
        return False


def test_sigint_during_run_until_returns_control():
    sim = granular.md.Simulation(particles=4000, volume_fraction=0.1, restitution=0.9, forcing=1.0, seed=3,
                                 check_every_event=False)
    sim.run_until(0.01)  # the signal may stop the next call before its first event
    t0 = sim.time
    with _InterruptWhenCaught() as interrupt:
        with pytest.raises(KeyboardInterrupt):
            sim.run_until(1e9)  # hours of work if not interrupted
    assert interrupt.sent
    assert sim.interrupted and t0 <= sim.time < 1e9
    sim.validate_state()
    t = sim.time
    sim.run_until(t + 0.01)  # goes on normally afterwards
    assert sim.time == t + 0.01
    # Python's own SIGINT handler is back in place.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_sigint_during_dsmc_run_until_returns_control():
    gas = granular.dsmc.Gas(particles=20000, restitution=0.5, seed=3)
    gas.run_until(gas.collision_time)  # the signal may stop the next call at its first refresh
    t0 = gas.time
    with _InterruptWhenCaught() as interrupt:
        with pytest.raises(KeyboardInterrupt):
            gas.run_until(1e9 * gas.collision_time)  # days of work if not interrupted
    assert interrupt.sent
    assert gas.interrupted and t0 <= gas.time < 1e9 * gas.collision_time
    t = gas.time
    gas.run_until(t + gas.collision_time)  # goes on normally afterwards
    assert not gas.interrupted and gas.time == t + gas.collision_time
    # The state is consistent: the energy bookkeeping closes to rounding.
    s = gas.snapshot()
    balance = s["initial_kinetic_energy"] + s["energy_injected"] - s["energy_dissipated"]
    scale = s["initial_kinetic_energy"] + s["energy_injected"] + s["energy_dissipated"]
    assert s["particles"] == 20000 and abs(s["kinetic_energy"] - balance) < 1e-9 * scale
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
