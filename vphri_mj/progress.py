"""A small progress bar on stderr, shown only when stderr is a terminal (quiet in CI and pipes)."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress("simulating paper-A", total) as p: p(k)``; prints nothing unless on a TTY."""

    def __init__(self, label: str, total: int, stream=None, enabled: bool | None = None, width: int = 28):
        self.label, self.total, self.width = label, max(1, total), width
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self._last = -1.0
        self._start = time.monotonic()

    def __call__(self, k: int) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        done = k + 1
        if now - self._last < 0.1 and done < self.total:
            return
        self._last = now
        frac = done / self.total
        filled = int(frac * self.width)
        elapsed = now - self._start
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] {100 * frac:5.1f}% "
                          f"{elapsed:5.1f}s eta {eta:4.1f}s")
        self.stream.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()
