"""Independent scenarios in parallel processes.

Each run is independent (its own model and data), so N runs spread over worker processes. On
Linux the workers are forked from a process that has already loaded the compiled loop; elsewhere
they are spawned and load it from numba's on-disk cache.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable
from concurrent.futures import Future, ProcessPoolExecutor

from .config import ScenarioConfig


def _summary(cfg: ScenarioConfig) -> dict:
    from .simulation import simulate

    return simulate(cfg).summary()


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1))


def executor(workers: int | None = None) -> ProcessPoolExecutor:
    """A process pool (fork where available: the children share the parent's compiled code)."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    return ProcessPoolExecutor(max_workers=workers or default_workers(), mp_context=multiprocessing.get_context(method))


def run_many(cfgs: Iterable[ScenarioConfig], workers: int | None = None, work: Callable = _summary,
             on_done: Callable[[int, object], None] | None = None) -> list:
    """work(cfg) for every config, in parallel processes; results in the configs' order.
    on_done(i, result) is called in the parent as each run finishes."""
    cfgs = list(cfgs)
    if (workers or default_workers()) == 1 or len(cfgs) <= 1:
        out = []
        for i, cfg in enumerate(cfgs):
            out.append(work(cfg))
            if on_done:
                on_done(i, out[-1])
        return out
    results: list = [None] * len(cfgs)
    with executor(workers) as pool:
        futures: dict[Future, int] = {pool.submit(work, cfg): i for i, cfg in enumerate(cfgs)}
        from concurrent.futures import as_completed

        for fut in as_completed(futures):
            i = futures[fut]
            results[i] = fut.result()
            if on_done:
                on_done(i, results[i])
    return results
