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


def jit(func=None, *, inline: bool = False):
    """Compile `func` with numba (nopython, cached, no GIL, no reference counting); without numba, `func`.

    ``inline=True`` makes numba inline the function into its callers (at numba's IR level): a
    function that takes the loop's parameter and state tuples is then not a call that copies them.

    The kernels are compiled without numba's reference-counting runtime (``_nrt=False``): they
    allocate nothing, and with the runtime every array taken from a tuple or passed to a kernel costs
    an atomic increment and decrement, which perf showed to be 14 % of a case-B step (about 1.7 us of
    12). Without it, a kernel that allocates (``np.empty``, a slice assignment that may need a
    temporary) fails to compile ("NRT required but not enabled"): write such copies as loops
    (kernels.copy)."""
    if func is None:
        return lambda f: jit(f, inline=inline)
    if not HAVE_NUMBA:
        func.py_func = func
        return func
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always" if inline else "never",
                      _nrt=False)(func)


def mujoco_library() -> str:
    """Path of the MuJoCo shared library that the mujoco Python package loads."""
    import mujoco

    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll"):
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if found:
            return found[0]
    raise RuntimeError(f"the MuJoCo shared library was not found in {here}")
