"""analysis.columns: the column-by-column extremes of a recorded signal are numpy's axis-0 reductions, to the bit."""

import numpy as np
import pytest

from vphri_mj.analysis.columns import column_max, column_min


def _views(rng):
    """Strided (rows, 6) views into a wider array, as a Recording's signals are, with ties, signed zeros and NaN."""
    whole = rng.normal(size=(2000, 40))
    yield whole[:, 3:9]
    tied = whole[:, 10:16]
    tied[::7] = tied.max(axis=0)  # the maximum many times over
    yield tied
    zeros = whole[:, 20:26].copy()
    zeros[:, 2] = np.where(rng.random(2000) < 0.5, 0.0, -0.0)  # a column of +0 and -0 only
    zeros[:, 4] = -np.abs(zeros[:, 4])
    zeros[5, 4] = -0.0
    yield zeros
    nan = whole[:, 30:36].copy()
    nan[17, 1] = np.nan
    yield nan
    yield whole[:1, :6]


@pytest.mark.parametrize("absolute", [False, True])
def test_the_extremes_are_the_axis_0_reductions_bit_for_bit(absolute):
    for a in _views(np.random.default_rng(3)):
        want = (np.abs(a) if absolute else a).max(axis=0)
        got = column_max(a, absolute=absolute)
        assert got.dtype == want.dtype and got.tobytes() == want.tobytes()
        assert column_min(a).tobytes() == a.min(axis=0).tobytes()


def test_a_zero_maximum_keeps_the_sign_the_whole_reduction_gives():
    a = np.array([[-0.0, 1.0], [0.0, 2.0], [-0.0, 3.0]])[:, :]
    assert np.signbit(column_max(a)) .tolist() == np.signbit(a.max(axis=0)).tolist()
    assert np.signbit(column_min(a)).tolist() == np.signbit(a.min(axis=0)).tolist()

