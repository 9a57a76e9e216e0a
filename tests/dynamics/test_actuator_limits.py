"""Actuator check: where a trajectory exceeds the torque, force and speed limits."""

import numpy as np
import pytest
from support import DEFAULT

from hybridpm.dynamics.actuator_limits import ActuatorLimits, check_actuators
from hybridpm.dynamics.inverse import DynamicsResult, inverse_dynamics
from hybridpm.dynamics.massprops import MassProperties
from hybridpm.kinematics.trajectory import sine


def _result(efforts, rates):
    n = len(efforts)
    zeros = np.zeros((n, 6))
    return DynamicsResult(
        np.arange(n) * 0.1, np.asarray(efforts, float), zeros, np.asarray(rates, float), zeros
    )


def test_intervals_peaks_and_limits_are_reported():
    efforts = np.zeros((10, 6))
    efforts[2:5, 1] = [120.0, -150.0, 110.0]  # motor 2 above 100 N m for samples 2..4
    efforts[8:, 1] = 101.0  # and again at the end
    efforts[:, 4] = 900.0  # piston 2 below its limit throughout
    rates = np.zeros((10, 6))
    rates[6, 5] = -0.7  # piston 3 too fast at one sample
    limits = ActuatorLimits(torque=[1e9, 100.0, 1e9], force=1000.0, piston_speed=0.5)
    found = check_actuators(_result(efforts, rates), limits)
    assert [(e.actuator, e.quantity) for e in found] == [
        ("Motor 2", "torque"),
        ("Motor 2", "torque"),
        ("Piston 3", "speed"),
    ]
    first, second, fast = found
    assert (first.start, first.end, first.peak_time, first.peak, first.limit) == pytest.approx(
        (0.2, 0.4, 0.3, -150.0, 100.0)
    )
    assert (second.start, second.end) == pytest.approx((0.8, 0.9))
    assert (fast.start, fast.end, fast.peak, fast.unit) == (
        pytest.approx(0.6),
        pytest.approx(0.6),
        -0.7,
        "m/s",
    )
    assert "Motor 2 torque -150 N m exceeds the limit 100 N m from t = 0.2 s to 0.4 s" in str(first)
    assert first.as_dict()["actuator"] == "Motor 2"


def test_no_limits_means_no_reports():
    efforts = np.full((5, 6), 1e12)
    assert check_actuators(_result(efforts, efforts), ActuatorLimits()) == []


def test_limit_at_the_value_is_not_exceeded():
    efforts = np.full((3, 6), 50.0)
    assert check_actuators(_result(efforts, np.zeros((3, 6))), ActuatorLimits(50.0, 50.0)) == []


def test_check_on_a_real_trajectory_finds_the_peak_of_the_yaw_sine():
    traj = sine(DEFAULT.reset_pose, "yaw", 0.3, 1.0, 1.0, 401)
    res = inverse_dynamics(DEFAULT, MassProperties.uniform(100.0, 1.5), traj)
    limit = 0.8 * res.peak_efforts[0]
    found = [
        e for e in check_actuators(res, ActuatorLimits(torque=limit)) if e.actuator == "Motor 1"
    ]
    # The yaw acceleration peaks twice per period: two intervals, each around a peak.
    assert len(found) == 2
    for e in found:
        assert abs(e.peak) > limit and e.start <= e.peak_time <= e.end
        inside = (res.times >= e.start) & (res.times <= e.end)
        assert np.all(np.abs(res.torques[inside, 0]) > limit)
    assert max(abs(e.peak) for e in found) == pytest.approx(res.peak_efforts[0])


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan, [1.0, 2.0]])
def test_bad_limits_are_rejected(bad):
    with pytest.raises(ValueError):
        ActuatorLimits(torque=bad)


def test_limits_must_be_actuator_limits():
    with pytest.raises(ValueError, match="limits must be ActuatorLimits"):
        check_actuators(_result(np.zeros((2, 6)), np.zeros((2, 6))), {"torque": 1})
