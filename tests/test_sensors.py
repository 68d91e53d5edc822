"""Encoder quantisation and numerical differentiation (paper §6)."""

import numpy as np
import pytest

from vphri_mj.errors import ConfigError
from vphri_mj.sensors import JointSensors


def test_quantised_position_and_differences():
    res, dt = 0.01, 0.001
    s = JointSensors(1, dt, resolution=res)
    s.reset(np.array([0.0]), np.array([0.0]))
    s.read(np.array([0.0149]), np.zeros(1), np.zeros(1))
    assert s.q[0] == pytest.approx(0.01) and s.qd[0] == pytest.approx(10.0) and s.qdd[0] == pytest.approx(1e4)
    s.read(np.array([0.0151]), np.zeros(1), np.zeros(1))
    assert s.q[0] == pytest.approx(0.02) and s.qd[0] == pytest.approx(10.0) and s.qdd[0] == pytest.approx(0.0)


def test_constant_speed_is_recovered_on_average():
    res, dt, speed = 2 * np.pi / 2**18, 0.001, 0.7
    s = JointSensors(1, dt, resolution=res)
    s.reset(np.zeros(1), np.array([speed]))
    readings = []
    for k in range(1, 2001):
        s.read(np.array([speed * k * dt]), np.zeros(1), np.zeros(1))
        readings.append(s.qd[0])
    readings = np.array(readings[1:])
    assert abs(readings.mean() - speed) < res / (dt * 2000) * 2  # telescoping sum: error <= 2 counts / T
    assert np.all(np.abs(readings - speed) <= res / dt + 1e-9)  # each reading within one count per step


def test_ideal_sensors_pass_through_and_bad_resolution():
    s = JointSensors(2, 0.001)
    s.read(np.array([1.0, 2.0]), np.array([3.0, 4.0]), np.array([5.0, 6.0]))
    assert s.q.tolist() == [1.0, 2.0] and s.qd.tolist() == [3.0, 4.0] and s.qdd.tolist() == [5.0, 6.0]
    with pytest.raises(ConfigError, match="sensors.resolution"):
        JointSensors(1, 0.001, resolution=-1.0)
