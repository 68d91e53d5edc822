"""A recorded signal's extremes over its rows, reduced column by column, equal to numpy's ``max(axis=0)`` to the bit.

A recorded signal of several columns (the joints') is a strided (rows, width) view into the recording's one
(steps, columns) array (sim.recording). numpy reduces such an array along its rows with an inner loop over the
width, one row at a time; one column alone (a 1-D strided array) it reduces in one loop. Measured on a 32 548-row
risk-map run, the recording out of the caches as after the run: the peak |qd| per joint 1.76 ms by the axis-0
reduction, 0.54 ms column by column; the peak g 1.14 against 0.80 ms. So each column is reduced
alone. The result is axis 0's to the bit: a maximum (minimum) that is neither zero nor NaN is the value of every
element equal to it, whatever order the elements are compared in; a zero (+0 and -0 compare equal, and which one
a reduction keeps depends on its order) or a NaN falls back to the whole array's ``max(axis=0)`` (``min``).
"""

from __future__ import annotations

import numpy as np


def _by_column(a: np.ndarray, reduce, absolute: bool) -> np.ndarray:
    a = np.asarray(a)
    whole = (lambda: reduce(np.abs(a), axis=0)) if absolute else (lambda: reduce(a, axis=0))
    if a.ndim != 2 or a.shape[0] == 0 or a.shape[1] == 0 or a.dtype.kind != "f":
        return whole()
    out = np.array([reduce(np.abs(a[:, j]) if absolute else a[:, j]) for j in range(a.shape[1])], a.dtype)
    if np.any((out == 0) | np.isnan(out)):  # a zero's sign or a NaN's bits: as the whole reduction gives them
        return whole()
    return out


def column_max(a: np.ndarray, absolute: bool = False) -> np.ndarray:
    """``a.max(axis=0)`` of a 2-D float array (``np.abs(a).max(axis=0)`` with `absolute`), the same bits."""
    return _by_column(a, np.max, absolute)


def column_min(a: np.ndarray) -> np.ndarray:
    """``a.min(axis=0)`` of a 2-D float array, the same bits."""
    return _by_column(a, np.min, False)

