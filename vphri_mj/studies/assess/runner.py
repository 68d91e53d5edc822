"""The runs of one assessment (``Runner``): each distinct scenario run once, on local worker processes
(core.executor: the workers end with their parent, each keeps its compiled loop and models between runs) or on
a Dask scheduler, a finished run kept for a resume (resume.py); and ``RunnerClosed``, what a search meets once
the assessment was interrupted.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from ...core.executor import open_executor
from .parts import Part
from .records import evaluate
from .resume import Kept, RunStore
from .scales import AtScales


class Runner:
    """Runs scenarios on local worker processes (core.executor: the workers end with their parent, each keeps
    its compiled loop and models between runs) or on a Dask scheduler, each distinct scenario once: two
    searches that ask for the same scales share the run. Thread-safe: each search has a thread."""

    def __init__(self, workers: int | None, scheduler: str | None, progress: Callable[[str], None] | None,
                 store: RunStore | None = None):
        self.executor = open_executor(workers, scheduler)
        self.store = store  # the finished runs kept for a resume (resume.py), or None
        # Fork the workers now, from the main thread, so they keep the parent-death signal (LocalExecutor.start:
        # forked from a search thread, a worker died with it, a broken pool in ur5e-pick-place-B's refinement).
        self.executor.start()
        self.futures: dict[tuple, Any] = {}
        self.items: dict[tuple, tuple] = {}
        self.counted: set[tuple] = set()
        self.lock = threading.Lock()
        self.progress, self.count, self.at_scales = progress, 0, AtScales()  # at_scales: each run's scenario once
        self.closed = False

    def submit(self, item):
        return self.executor.submit(evaluate, item)

    def _future(self, cfg, case: str, scales: tuple[float, ...], part: Part | None):
        key = (case, scales, None if part is None else part.name, getattr(cfg.task, "program", None))
        with self.lock:
            fut = self.futures.get(key)
            if fut is None and self.closed:  # interrupted: no new run (nor its scenario's plan)
                raise RunnerClosed("the assessment's runs were cancelled (Ctrl-C or an error in a search)")
            if fut is None:
                name = f"{case}:" + ",".join(f"{s:.6g}" for s in scales) + ("" if part is None else f":{part.name}")
                run = self.at_scales(cfg, case, scales, part)
                fut = self.store.get(name, run) if self.store else None
                self.futures[key] = fut = fut or self.submit((name, run))
                self.items[key] = (name, run)
        return key, fut

    def prefetch(self, cfg, items) -> None:
        """Submit the runs (case, scales, part) at once, so that the workers have them all (record collects)."""
        for case, scales, part in items:
            self._future(cfg, case, scales, part)

    def record(self, cfg, case: str, scales: tuple[float, ...], part: Part | None = None) -> dict:
        key, fut = self._future(cfg, case, scales, part)
        rec = fut.result()
        with self.lock:
            if key not in self.counted:
                self.counted.add(key)
                self.count += 1
                kept = isinstance(fut, Kept)
                if self.store and not kept:
                    self.store.put(*self.items[key], rec)
                if self.progress:
                    self.progress(f"run {self.count}: case {case}, scales {rec['key'].split(':')[1]}"
                                  + ("" if part is None else f", {part.name}") + ": "
                                  + ("valid" if rec["valid"] else "invalid") + (" (kept from before)" if kept else ""))
        return rec

    def tally(self) -> list[dict]:
        """Per case and generated part: the valid and invalid runs made (each distinct run once)."""
        out: dict[tuple, list[int]] = {}
        for (case, _, part, _), fut in list(self.futures.items()):
            if self.executor.finished(fut):
                out.setdefault((case, part), [0, 0])[0 if fut.result()["valid"] else 1] += 1
        return [{"case": c, "body_part": p, "valid": v, "invalid": i} for (c, p), (v, i) in out.items()]

    def close(self, cancel: bool = False) -> None:
        """Release the executor: at once, dropping the work not done (`cancel`), or once the work is done."""
        self.closed = True
        self.executor.close(cancel=cancel)


class RunnerClosed(RuntimeError):
    """A run asked for after the Runner was closed (an interrupted assessment's searches end on it)."""
