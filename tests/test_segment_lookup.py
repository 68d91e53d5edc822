"""kernels.segment, the piece a piecewise trajectory is in at time t, by binary search: the last piece whose
start is at or before t (0 before the first), as a scan over every start gives it, on non-decreasing starts
with repeats, at the starts themselves, between them, before the first and after the last."""

import numpy as np

from vphri_mj.sim import kernels as K


def _scan(t, starts):  # the definition, written out
    i = 0
    for j in range(1, len(starts)):
        if starts[j] <= t:
            i = j
    return i


def test_the_binary_search_is_the_scan():
    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(1, 40))
        starts = np.cumsum(rng.choice([0.0, 0.001, 0.5, 1.25], size=n)) - rng.uniform(0, 1)  # repeats: 0 steps
        ts = np.concatenate([starts, starts - 1e-12, starts + 1e-12, [starts[0] - 1.0, starts[-1] + 1.0],
                             rng.uniform(starts[0] - 1, starts[-1] + 1, 20)])
        for t in ts:
            assert K.segment(float(t), starts) == _scan(float(t), starts), (starts, t)


def test_a_programs_millisecond_pieces():
    dt = 0.001
    starts = (np.arange(46_000) - 0.5) * dt  # robots.program.task.segments: one piece per sample, centred on it
    for k in (0, 1, 17, 22_999, 45_999):
        assert K.segment(k * dt, starts) == k
    assert K.segment(-1.0, starts) == 0 and K.segment(100.0, starts) == 45_999
