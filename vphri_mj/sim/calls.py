"""A compiled function called many times with arguments of the same types, without numba's dispatch each time.

numba's dispatcher finds the compiled version for a call's argument types on every call. For plain arrays and
numbers it does so in C, but the loop's (params, state) named tuples fall back to Python: about 50-120 us per
call of loop.run_steps (measured: 68 us on a quiet core, 122 us under load, against 8 us for the compiled
version's own entry point), paid at every chunk of every run. ``FastCall.bind`` finds the entry point once per
run, for the types of its arguments: ``type_key`` describes each argument as numba types it (the class of a
tuple and its items', an array's dtype, ndim, layout and flags, a scalar's class); a key seen before gives the
same entry point, a new one is resolved by numba itself (``typeof_pyval``) after a first call through the
dispatcher (which compiles or loads what is missing). Arguments of any other kind go through the dispatcher
every call. The compiled code is the same either way: only the way to it changes.
"""

from __future__ import annotations

import numpy as np


class Untyped(Exception):
    """An argument type_key does not describe: call through the dispatcher."""


def type_key(x):
    """What numba's typeof reads of `x`, as a hashable key: equal keys, equal numba types."""
    if isinstance(x, np.ndarray):
        f = x.flags
        return ("a", x.dtype.str, x.ndim, f.c_contiguous, f.f_contiguous, f.writeable, f.aligned)
    if isinstance(x, tuple):
        return (type(x), *(type_key(item) for item in x))
    if isinstance(x, np.generic):
        return (type(x), x.dtype.str)
    if isinstance(x, (bool, int, float)):
        return type(x)
    raise Untyped(type(x).__name__)


class FastCall:
    """``call = FastCall(dispatcher).bind(args)``: then ``call(*args)`` runs dispatcher(*args) by the entry point of
    its compiled version, for arguments of the types of `args` (the caller passes the same kinds of values: the
    same arrays and tuples, numbers of the same classes)."""

    def __init__(self, dispatcher):
        self.dispatcher = dispatcher
        self.entries: dict = {}  # type key -> entry point
        # a numba dispatcher (not the plain function of NUMBA_DISABLE_JIT=1 or of a machine without numba)
        self.compiled = hasattr(dispatcher, "overloads") and hasattr(dispatcher, "typeof_pyval")

    def bind(self, args: tuple) -> _Bound:
        try:
            key = tuple(type_key(a) for a in args) if self.compiled else None
        except Untyped:
            key = None
        return _Bound(self, key)


class _Bound:
    def __init__(self, owner: FastCall, key):
        self.owner, self.key = owner, key
        self.entry = owner.entries.get(key) if key is not None else None

    def __call__(self, *args):
        if self.entry is not None:
            return self.entry(*args)
        d = self.owner.dispatcher
        out = d(*args)  # compiles or loads the version for these types if need be
        if self.key is not None:
            overload = d.overloads.get(tuple(d.typeof_pyval(a) for a in args))
            if overload is not None:
                self.entry = self.owner.entries[self.key] = overload.entry_point
        return out
