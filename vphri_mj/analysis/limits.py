"""The robot's rated limits checked on a run, whatever made it exceed them.

The stability check (stability.py) catches numerical instability before a run; this module flags
a run whose physics went beyond what the robot can do (a joint faster than its rated speed), so
that no result is read as if a real arm could have produced it.
"""

from __future__ import annotations

import numpy as np

from .columns import column_max


def joint_speed_check(qd: np.ndarray, joint_names, rated) -> dict:
    """Peak |qd| per joint [rad/s] against the robot's rated speeds (vphri_mj.robots: Robot.speed_limit);
    the joints that exceeded them. rated = None
    (a user's MJCF without a max_joint_speed table): the peaks only."""
    qd = np.asarray(qd, float)
    if rated is None:
        peak = column_max(qd, absolute=True) if qd.size else np.zeros(qd.shape[-1] if qd.ndim == 2 else 0)
        return {"peak_joint_speed_rad_s": peak.tolist(), "rated_joint_speed_rad_s": None,
                "joint_speed_exceeded": [], "peak_speed_over_rated": None}
    peak = column_max(qd, absolute=True) if qd.size else np.zeros(len(rated))
    rated = np.asarray(rated, float)
    over = [str(joint_names[j]) for j in range(rated.size) if peak[j] > rated[j]]
    return {"peak_joint_speed_rad_s": peak.tolist(), "rated_joint_speed_rad_s": rated.tolist(),
            "joint_speed_exceeded": over,
            "peak_speed_over_rated": float(np.max(peak / rated)) if peak.size else 0.0}
