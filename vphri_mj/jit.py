"""Compilation of the per-step kernels with numba (cached on disk), with a pure-Python fallback.

Every kernel is written once, as plain Python over preallocated numpy arrays, and decorated with
``jit``. With numba it is compiled (``nopython``, cached in __pycache__ so the command line starts
quickly); its Python form stays callable as ``kernel.py_func``. ``NUMBA_DISABLE_JIT=1`` in the
environment runs every kernel and the whole loop as plain Python (tests/test_compiled.py checks
both paths give the same time series). Without numba installed everything runs as Python.
"""

from __future__ import annotations

import glob
import os

try:  # numba compiles the loop; it is a dependency, but the code runs without it
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    numba = None
    HAVE_NUMBA = False

DISABLED = (not HAVE_NUMBA) or os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")


def jit(func):
    """Compile `func` with numba (nopython, cached, no GIL); identity without numba."""
    if not HAVE_NUMBA:
        func.py_func = func
        return func
    return numba.njit(cache=True, nogil=True, error_model="numpy")(func)


def mujoco_library() -> str:
    """Path of the MuJoCo shared library that the mujoco Python package loads."""
    import mujoco

    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll"):
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if found:
            return found[0]
    raise RuntimeError(f"the MuJoCo shared library was not found in {here}")
