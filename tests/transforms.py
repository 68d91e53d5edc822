"""The elementary homogeneous transforms the model tests build their expected frames from (tests/test_model.py,
tests/test_robot_models.py): written here, not taken from the package nor from scripts/derive_ur3_inertials.py,
so that no expectation shares code with the model or the derivation it checks."""

import numpy as np


def rx(a):
    """A rotation by `a` [rad] about x, 4 x 4."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rz(a):
    """A rotation by `a` [rad] about z, 4 x 4."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def tr(x, y, z):
    """A translation by (x, y, z) [m], 4 x 4."""
    t = np.eye(4)
    t[:3, 3] = [x, y, z]
    return t
