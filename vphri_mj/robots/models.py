"""Compiled MuJoCo models reused between the runs of one process (a sweep's worker builds the same robot
hundreds of times).

A model is compiled once per file and handed out as a copy (``copy.deepcopy``: MuJoCo's mj_copyModel, every
array as it is, so a run cannot tell a copy from a fresh compile and may change its copy as it likes). An
entry is kept while none of the files it was read from changed (their modification times and sizes,
robots.assets.current_files: the MJCF file, its includes and assets and their folders, stat'ed at each use),
at most SIZE of them (the least recently used goes first). Measured on the UR3's scene: compiling 24 ms, a copy with
the files' stat 1.3 ms.
"""

from __future__ import annotations

import copy
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path

import mujoco

from ..sim.dynamics import geomless_model
from .assets import current_files

#: Entries per cache: a sweep has a few bases (robots), each with a scene and its contact-free copy.
SIZE = 8


class ModelCache:
    """`build(path)` by resolved path, as copies; an error of `build` is raised each time (not kept)."""

    def __init__(self, build: Callable[[Path], mujoco.MjModel], size: int = SIZE):
        self.build, self.size = build, size
        self.entries: OrderedDict[Path, tuple[tuple[Path, ...], tuple, mujoco.MjModel]] = OrderedDict()

    def __call__(self, path) -> mujoco.MjModel:
        path = Path(path).resolve()
        entry = self.entries.get(path)
        files, stamp = current_files(path)
        if entry is None or entry[1] != stamp:
            model = self.build(path)
            entry = (files, stamp, model)
            self.entries[path] = entry
            while len(self.entries) > self.size:
                self.entries.popitem(last=False)
        self.entries.move_to_end(path)
        return copy.deepcopy(entry[2])


#: The scene of a model file as MuJoCo compiles it (robots.assets.load_model).
scene = ModelCache(lambda path: mujoco.MjModel.from_xml_path(str(path)))
#: Its contact-free copy's lean model (sim.dynamics.geomless_model; ValueError where it cannot be made).
geomless = ModelCache(geomless_model)
