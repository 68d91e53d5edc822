"""sim.calls: the loop called by its compiled entry point once a run's argument types are known, the same results
as through numba's dispatcher; a type key that tells apart what numba types apart."""

from typing import NamedTuple

import numpy as np
import pytest

from vphri_mj.sim.calls import FastCall, Untyped, type_key
from vphri_mj.sim.jit import DISABLED, jit


class Pair(NamedTuple):
    a: np.ndarray
    b: np.ndarray


@jit
def _scaled_sum(p, k, x):
    s = 0.0
    for i in range(p.a.shape[0]):
        s += p.a[i] * p.b[i]
    return s * k + x


def test_type_key_tells_apart_what_numba_types_apart():
    x = np.zeros(3)
    assert type_key(x) == type_key(np.ones(3))
    assert type_key(x) != type_key(np.zeros(3, np.int64))  # dtype
    assert type_key(x) != type_key(np.zeros((3, 1)))  # ndim
    assert type_key(np.zeros((3, 2))) != type_key(np.zeros((3, 2))[:, 0:1])  # layout (a strided view)
    ro = np.zeros(3)
    ro.flags.writeable = False
    assert type_key(x) != type_key(ro)  # numba types a read-only array apart
    assert type_key(Pair(x, x)) != type_key((x, x))  # the tuple's class
    assert type_key(1) != type_key(1.0) != type_key(True)
    with pytest.raises(Untyped):
        type_key([1, 2])


@pytest.mark.skipif(DISABLED, reason="the entry point is numba's")
def test_the_entry_point_is_found_once_and_gives_the_dispatchers_result():
    fast = FastCall(_scaled_sum)
    p = Pair(np.arange(4.0), np.full(4, 0.5))
    call = fast.bind((p, 2, 1.0))
    assert call.entry is None or len(fast.entries) == 1  # a fresh FastCall: resolved at the first call
    assert call(p, 2, 1.0) == _scaled_sum(p, 2, 1.0) == 7.0
    assert call.entry is not None and len(fast.entries) == 1
    again = fast.bind((Pair(np.ones(4), np.ones(4)), 3, 0.5))  # same types: the known entry point at once
    assert again.entry is call.entry and again(Pair(np.ones(4), np.ones(4)), 3, 0.5) == 12.5
    other = fast.bind((Pair(np.ones(4, np.int64), np.ones(4)), 3, 0.5))  # another type: not that entry point
    assert other.entry is None and other(Pair(np.ones(4, np.int64), np.ones(4)), 3, 0.5) == 12.5
    assert len(fast.entries) == 2


def test_without_numba_the_plain_function_is_called():
    fast = FastCall(_scaled_sum.py_func)
    p = Pair(np.arange(4.0), np.full(4, 0.5))
    call = fast.bind((p, 2, 1.0))
    assert call(p, 2, 1.0) == 7.0 and call.entry is None and not fast.entries
