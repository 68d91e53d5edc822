"""Ctrl-C during an assessment's searches ends them at once (assess._searches): the runs not done are dropped
before the searches' thread pool is waited for, so each search ends at its next run. Before, the pool's own
exit waited for every search to finish first: an interrupted `vphri assess examples/palletise.toml` (78
searches, one thread each) kept running after SIGINT. Here the searches wait on runs that never finish unless
cancelled, and a real SIGINT reaches the main thread while it waits for them."""

from __future__ import annotations

import signal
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
    # Python's own Ctrl-C (KeyboardInterrupt), whatever handler an earlier test of this process left
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    runs = _Runs()
    monkeypatch.setattr(A, "search_segment", lambda runner, *a, **kw: runner.wait_for_a_run())
    jobs = [("A", 0), ("B", 0), ("B-physical", 0)]
    main = threading.get_ident()
    valve_used = threading.Event()
    done = threading.Event()

    def interrupt():
        for _ in jobs:  # every search waiting on its run
            assert runs.started.acquire(timeout=VALVE_S)
        signal.pthread_kill(main, signal.SIGINT)
        if not done.wait(VALVE_S):  # the old behaviour: the searches never end by themselves; end them
            valve_used.set()
            runs.close(cancel=True)

    t = threading.Thread(target=interrupt)
    t.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            A._searches(runs, None, jobs, 0.05, 1.0, 0.05)
    finally:
        done.set()
        t.join()
        signal.signal(signal.SIGINT, previous)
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
