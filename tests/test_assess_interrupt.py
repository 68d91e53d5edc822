"""Ctrl-C during an assessment's searches ends them at once (assess._searches): the runs not done are dropped
before the searches' thread pool is waited for, so each search ends at its next run. Before, the pool's own
exit waited for every search to finish first: an interrupted `vphri assess examples/palletise.toml` (78
searches, one thread each) kept running after SIGINT. Here two searches wait on runs that never finish unless
cancelled while the third meets the Ctrl-C."""

from __future__ import annotations

import threading
from concurrent.futures import Future

import pytest

from vphri_mj.studies.assess import assess as A
from vphri_mj.studies.assess.runner import RunnerClosed

#: How long the test waits for the interrupt to end the searches before it ends them itself [s]: far longer
#: than delivering a signal and cancelling three futures takes, on any load.
VALVE_S = 30.0


class _Runs:
    """A Runner's part the searches use: runs that finish only when cancelled (close(cancel=True))."""

    def __init__(self):
        self.futures: list[Future] = []
        self.lock = threading.Lock()
        self.closed = False
        self.started = threading.Semaphore(0)

    def wait_for_a_run(self):
        with self.lock:
            if self.closed:
                raise RunnerClosed("closed")
            fut = Future()
            self.futures.append(fut)
        self.started.release()
        return fut.result()  # raises once cancelled

    def close(self, cancel: bool = False) -> None:
        with self.lock:
            self.closed = True
            for f in self.futures:
                f.set_exception(RunnerClosed("cancelled"))
            self.futures.clear()


def test_ctrl_c_ends_the_searches_without_waiting_for_them(monkeypatch):
    """The Ctrl-C (KeyboardInterrupt) reaches _searches' wait for a search's result, as a real one in the main
    thread does (measured: `vphri assess examples/pick-place.toml` interrupted 45 s in exits 130 in 0.5 s):
    here raised by the first search once the other two wait on their runs, with no signal, whose delivery to
    a pytest worker's thread is the machine's to time."""
    runs = _Runs()
    others = [("B", 0), ("B-physical", 0)]

    def search(runner, cfg, case, *a, **kw):
        if case != "A":
            return runner.wait_for_a_run()
        for _ in others:  # both other searches waiting on their runs
            assert runner.started.acquire(timeout=VALVE_S)
        raise KeyboardInterrupt

    monkeypatch.setattr(A, "search_segment", search)
    valve_used, done = threading.Event(), threading.Event()

    def valve():  # the old behaviour: the searches never end by themselves; end them, and say so
        if not done.wait(VALVE_S):
            valve_used.set()
            runs.close(cancel=True)

    t = threading.Thread(target=valve)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            A._searches(runs, None, [("A", 0), *others], 0.05, 1.0, 0.05)
    finally:
        done.set()
        t.join()
    assert not valve_used.is_set(), "the searches ended only when the test cancelled their runs"
    assert runs.closed  # the runs were dropped by the interrupted searches themselves


def test_a_closed_runner_refuses_a_new_run_before_resolving_it():
    """After the cancel, a search asking for a run it has not got yet fails at once (RunnerClosed), without
    resolving its scenario (a program's plan, seconds) or submitting it."""
    runner = object.__new__(A.Runner)  # no executor: nothing may reach it
    runner.lock, runner.futures, runner.closed = threading.Lock(), {}, True

    class _Cfg:
        class task:
            program = None

    with pytest.raises(RunnerClosed):
        runner._future(_Cfg, "A", (1.0,), None)
