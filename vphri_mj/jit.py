"""Compilation of the per-step kernels with numba (cached on disk), with a pure-Python fallback.

Every kernel is written once, as plain Python over preallocated numpy arrays, and decorated with
``jit``. With numba it is compiled (``nopython``, cached in __pycache__ so the command line starts
quickly, the cache keyed on all of the package's sources so that no edit leaves stale code in
it); its Python form stays callable as ``kernel.py_func``. ``NUMBA_DISABLE_JIT=1`` in the
environment runs every kernel and the whole loop as plain Python (tests/test_compiled.py checks
both paths give the same time series). Without numba installed everything runs as Python.
"""

from __future__ import annotations

import glob
import hashlib
import os

try:  # numba compiles the loop; it is a dependency, but the code runs without it
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    numba = None
    HAVE_NUMBA = False

DISABLED = (not HAVE_NUMBA) or os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")


def source_fingerprint(paths) -> str:
    """sha256 over the given files' bytes, in order."""
    h = hashlib.sha256()
    for path in paths:
        with open(path, "rb") as f:
            h.update(f.read())
    return h.hexdigest()


#: The package's Python sources, hashed into every cached kernel's key. numba compiles a kernel's
#: callees into it and checks only the kernel's own file for changes (numba issue #1833): without
#: this, a change to kernels.py would leave the cached loop running the old kernels.
SOURCES = sorted(glob.glob(os.path.join(os.path.dirname(os.path.abspath(__file__)), "*.py")))
FINGERPRINT = source_fingerprint(SOURCES)

if HAVE_NUMBA:
    from numba.core.caching import FunctionCache

    class _Cache(FunctionCache):
        """numba's on-disk cache, its key extended by the fingerprint of the package's sources."""

        def _index_key(self, sig, codegen):
            return (*super()._index_key(sig, codegen), FINGERPRINT)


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
    dispatcher = numba.njit(nogil=True, error_model="numpy", inline="always" if inline else "never",
                            _nrt=False)(func)
    dispatcher._cache = _Cache(func)  # what cache=True does (Dispatcher.enable_caching), with our key
    return dispatcher


def mujoco_library() -> str:
    """Path of the MuJoCo shared library that the mujoco Python package loads."""
    import mujoco

    here = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco*.dll"):
        found = sorted(glob.glob(os.path.join(here, pattern)))
        if found:
            return found[0]
    raise RuntimeError(f"the MuJoCo shared library was not found in {here}")
