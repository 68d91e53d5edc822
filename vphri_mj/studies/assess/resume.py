"""An interrupted ``vphri assess`` resumes: every finished run is kept, as a sweep keeps its results.

The runs are kept beside the output directory, in ``.<out>.runs/`` (the output itself is written at once
when the assessment ends, core.outputs.staged_directory, so a half-written one never exists). Each run is one
JSON file, named by the SHA-256 of the run's key and of its whole scenario as resolved (``repr`` of the frozen
config: every number to its last bit), and holds its RunRecord's data (records.evaluate). The same command
again finds them, says how many it keeps, and runs only the rest; a run whose scenario changed in any field
has another name and runs again. A record is what its run gave: the runs are deterministic, so a resumed
assessment writes the outputs of an uninterrupted one (tests/test_assess_resume.py). The directory is removed
when the assessment has written its outputs.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

#: The kept runs' directory of an output directory `out` (beside it, hidden).
SUFFIX = ".runs"


def runs_directory(out: str | os.PathLike) -> Path:
    out = Path(out)
    return out.parent / f".{out.name}{SUFFIX}"


class Kept:
    """A kept run's result where a future is expected (core.executor: done, not cancelled, no exception)."""

    status = "finished"

    def __init__(self, record: dict[str, Any]):
        self.record = record

    def result(self) -> dict[str, Any]:
        return self.record

    def done(self) -> bool:
        return True

    def cancelled(self) -> bool:
        return False

    def exception(self) -> None:
        return None


class RunStore:
    """The finished runs of one output directory (module docstring)."""

    def __init__(self, out: str | os.PathLike):
        self.path = runs_directory(out)
        self.found = sorted(self.path.glob("*.json")) if self.path.is_dir() else []
        self.kept = 0  # how many of them this assessment used

    @staticmethod
    def name(key: str, cfg) -> str:
        return hashlib.sha256(f"{key}\n{cfg!r}".encode()).hexdigest()[:32] + ".json"

    def get(self, key: str, cfg) -> Kept | None:
        """The kept run of `key` with the scenario `cfg`, or None."""
        f = self.path / self.name(key, cfg)
        if not f.is_file():
            return None
        try:
            record = json.loads(f.read_text())
        except (OSError, ValueError):  # a file cut short by a crash: run it again
            return None
        if record.get("key") != key:
            return None
        self.kept += 1
        return Kept(record)

    def put(self, key: str, cfg, record: dict[str, Any]) -> None:
        """Keep a finished run (written to a temporary name, then renamed: never half a file)."""
        self.path.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".run-", dir=self.path)
        with os.fdopen(fd, "w") as fh:
            json.dump(record, fh)
        os.replace(tmp, self.path / self.name(key, cfg))

    def remove(self) -> None:
        """The assessment wrote its outputs: the kept runs are no longer needed."""
        shutil.rmtree(self.path, ignore_errors=True)
