"""Independent scenarios in parallel processes, and a process pool that stops at once on Ctrl-C.

Each run is independent (its own model and data), so N runs spread over worker processes. Where
fork exists (Linux, macOS) the workers are forked, and share the parent's compiled loop if it had
loaded it (a sweep's parent has not: each worker loads it from numba's on-disk cache, about a second);
elsewhere they are spawned and load it from that cache.

Why a pool of our own (``Pool``, a ``ProcessPoolExecutor``) rather than the plain one: Ctrl-C at a
terminal (and ``timeout -s INT``) sends SIGINT to the whole process group, workers included, and the
plain pool then misbehaves in three ways (CPython 3.11's ``concurrent/futures/process.py``):

- A busy worker takes the KeyboardInterrupt for its work item's exception and goes on with the next
  item; an idle one dies, which breaks the pool (BrokenProcessPool in the parent instead of a clean
  interruption).
- ``shutdown(wait=False, cancel_futures=True)`` only asks the pool's manager thread to cancel the
  pending work; the thread does it through a weak reference to the executor. If the executor is
  garbage-collected before that thread runs (e.g. the function holding it returns within a few
  milliseconds), nothing is cancelled, and at interpreter exit ``_python_exit`` joins the manager
  thread without a time limit, i.e. waits for every queued run (minutes for a whole sweep).
- ``timeout -s INT`` signals the process and then its whole group, so the parent gets SIGINT twice
  (so does a user who presses Ctrl-C again). The second KeyboardInterrupt can abort that join
  ("Exception ignored in: <module 'threading'>"); the interpreter then runs multiprocessing's atexit
  handler, which first stops the call queue's feeder thread and then joins the workers without a
  time limit, while the workers wait for work that the stopped feeder never sends: a deadlock until
  the workers are killed by hand. (Reproduced: 1 of 8 runs of ``timeout -s INT 6 vphri sweep
  speed-envelope``; faulthandler showed the parent in ``util._exit_function`` joining a worker, both
  workers idle in ``call_queue.get``, the pool thread waiting for results. The 7 others exited 1 to
  12 s after the signal, running queued runs after printing "interrupted".)
- The pool's ``__exit__`` (``shutdown(wait=True)``) also waits for every queued run.

``Pool`` therefore (1) makes its workers ignore SIGINT (an initializer; SIGINT is held in the parent
while workers are forked, so none can be interrupted before that initializer ran), so that only the
parent decides, and (2) has ``stop()``: cancel the pending work while the executor is surely alive,
end the worker processes (SIGTERM, then SIGKILL) and join them and the manager thread within a bound.
Leaving a ``with Pool(...)`` block by an exception (Ctrl-C included) calls ``stop()``.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any

#: How long stop() waits in all for the workers and the pool's manager thread [s]. A worker ends within
#: milliseconds of SIGTERM (the loop installs no SIGTERM handler), so this bound is only reached by a
#: process stuck in the kernel; it is then sent SIGKILL and waited for 1 s more.
STOP_TIMEOUT_S = 5.0
#: Of which at most this long for the pool's thread to cancel the queued work (it takes milliseconds).
CANCEL_WAIT_S = 1.0


class SigintHold:
    """What ``hold_sigint`` or ``sigint_once`` saw: ``received`` is True if a SIGINT arrived during the
    block and was held back (or, for sigint_once, came after the first); ``signalled`` is True once the
    first SIGINT of a sigint_once block came, even if the KeyboardInterrupt it raised was swallowed
    (Python ignores exceptions raised in weakref callbacks and ``__del__``: a KeyboardInterrupt raised
    while one runs is printed as "Exception ignored" and lost)."""

    received = False
    signalled = False


@contextlib.contextmanager
def sigint_handler(handler: Callable) -> Iterator[Any]:
    """The block with `handler` as SIGINT's handler, the one in place before restored when it ends (and
    yielded); outside the main thread (where Python cannot set handlers) the block runs unchanged, and
    None is yielded."""
    if threading.current_thread() is not threading.main_thread():
        yield None
        return
    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield previous
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def hold_sigint(deliver: bool = True) -> Iterator[SigintHold]:
    """Hold Ctrl-C (SIGINT) for the block: a SIGINT that arrives is only remembered, and when the block
    ends it is delivered again to the handler that was in place (``deliver``; usually a
    KeyboardInterrupt) or only reported in ``.received`` (``deliver=False``, for clean-up that must
    finish). Outside the main thread (where Python cannot set handlers) the block runs unchanged."""
    hold = SigintHold()

    def remember(signum, frame):
        hold.received = True

    previous = None
    try:
        with sigint_handler(remember) as previous:
            yield hold
    finally:  # the handler in place again: deliver what was held to it
        if hold.received and deliver:
            signal.raise_signal(signal.SIGINT)
        elif hold.received and hasattr(previous, "note"):
            previous.note()  # inside sigint_once: that SIGINT was its first (or a later one) all the same


@contextlib.contextmanager
def sigint_once() -> Iterator[SigintHold]:
    """For the block, the first SIGINT raises KeyboardInterrupt and later ones are only counted
    (``.received``): the clean-up after an interruption cannot itself be cut short. A second SIGINT is
    common: ``timeout -s INT`` signals the process and then its whole process group, the process
    included, and an impatient user presses Ctrl-C twice. Outside the main thread the block runs
    unchanged."""
    hold = SigintHold()
    count = [0]

    def note():
        count[0] += 1
        if count[0] == 1:
            hold.signalled = True
            return True
        hold.received = True
        return False

    def once(signum, frame):
        if note():
            raise KeyboardInterrupt

    once.note = note
    with sigint_handler(once):
        yield hold


#: How often a worker's watchdog checks that its parent is alive [s] (where the kernel cannot tell it).
WATCHDOG_S = 1.0
#: Linux's prctl option: a signal to this process when its parent thread ends (<linux/prctl.h>).
_PR_SET_PDEATHSIG = 1


def _end_with_parent(parent: int, from_main_thread: bool = True) -> None:
    """End this worker when its parent process is gone: ``kill -9`` of a sweep (an out-of-memory killer,
    a CI timeout) runs no clean-up in the parent, and its workers would otherwise wait for work for ever.
    On Linux the kernel sends SIGTERM (prctl PR_SET_PDEATHSIG; the worker installs no SIGTERM handler, so
    it ends at once); elsewhere, and as a fallback, a daemon thread checks every WATCHDOG_S that the
    parent is still this process's parent. A parent that died before either was set up is seen at once.
    PR_SET_PDEATHSIG fires when the parent *thread* that forked the worker ends: it is set only for a
    worker forked from the parent's main thread (`from_main_thread`), which lives as long as the process;
    one forked from another thread (a short-lived search thread) has the watchdog alone."""
    if os.getppid() != parent:
        os._exit(1)
    if not from_main_thread:
        _watchdog(parent)
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the watchdog alone
        pass
    if os.getppid() != parent:  # died between the first check and prctl
        os._exit(1)
    _watchdog(parent)


def _watchdog(parent: int) -> None:
    """A daemon thread that ends this worker once `parent` is no longer its parent (checked every WATCHDOG_S)."""
    def watch():
        while True:
            time.sleep(WATCHDOG_S)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="vphri-parent-watchdog", daemon=True).start()


def _worker_init(parent: int, from_main_thread: bool, initializer: Callable | None, initargs: tuple) -> None:
    """In each worker: Ctrl-C is the parent's business (it stops the workers with SIGTERM), and the
    worker ends when its parent is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _end_with_parent(parent, from_main_thread)
    if initializer is not None:
        initializer(*initargs)


class Pool(ProcessPoolExecutor):
    """A ProcessPoolExecutor whose workers ignore SIGINT and which ``stop()`` ends within a bound."""

    def __init__(self, max_workers: int | None = None, mp_context=None, initializer: Callable | None = None,
                 initargs: tuple = ()):
        self._worker_args = (initializer, initargs)
        super().__init__(max_workers=max_workers, mp_context=mp_context, initializer=_worker_init,
                         initargs=(os.getpid(), True, initializer, initargs))

    def submit(self, fn, /, *args, **kwargs) -> Future:
        # Workers are forked here (at the first submit with fork, on demand with spawn), by the thread that
        # submits: whether it is the main thread decides their parent-death signal (_end_with_parent), so
        # the arguments they start with say it (ProcessPoolExecutor reads _initargs when it starts one).
        # SIGINT is held so that a Ctrl-C cannot interrupt the pool half-started, nor a child before
        # _worker_init.
        self._initargs = (os.getpid(), threading.current_thread() is threading.main_thread(), *self._worker_args)
        with hold_sigint():
            return super().submit(fn, *args, **kwargs)

    def stop(self, timeout: float = STOP_TIMEOUT_S) -> None:
        """Stop now: cancel the work not yet started, end the worker processes (running work is lost) and
        wait for them and the pool's thread at most `timeout` seconds in all. Safe to call twice."""
        deadline = time.monotonic() + timeout
        with hold_sigint(deliver=False):
            processes = list((self._processes or {}).values())
            manager = self._executor_manager_thread
            self.shutdown(wait=False, cancel_futures=True)
            # The manager thread cancels the pending work and then clears this flag; `self` is alive
            # meanwhile (this frame holds it), so the cancellation cannot be lost. Waiting for it
            # before ending the workers also keeps cancelled futures out of the thread's clean-up of a
            # broken pool (which would set an exception on them and fail).
            cancelled_by = min(deadline, time.monotonic() + CANCEL_WAIT_S)
            while manager is not None and manager.is_alive() and self._cancel_pending_futures \
                    and time.monotonic() < cancelled_by:
                time.sleep(0.005)
            for p in processes:
                if p.is_alive():
                    p.terminate()
            for p in processes:
                p.join(max(0.0, deadline - time.monotonic()))
                if p.is_alive():
                    p.kill()
                    p.join(1.0)
            if manager is not None:
                manager.join(max(0.0, deadline - time.monotonic()))

    def __exit__(self, exc_type, exc_val, exc_tb):
        if exc_type is not None:  # Ctrl-C or an error: do not wait for the queued work
            self.stop()
            return False
        return super().__exit__(exc_type, exc_val, exc_tb)


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def pool(workers: int | None = None, initializer: Callable | None = None, initargs: tuple = ()) -> Pool:
    """A process pool (fork where available: the children share the parent's compiled code); studies use it
    through core.executor (``local``)."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    return Pool(max_workers=workers or default_workers(), mp_context=multiprocessing.get_context(method),
                initializer=initializer, initargs=initargs)
