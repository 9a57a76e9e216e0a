"""Kinematic calibration: synthetic measurements of perturbed machines come back.

Noise of the synthetic measurements (stated, as a laser tracker and good encoders give):
0.01 mm per position coordinate, 0.001 deg per rotation component, 0.0005 deg per motor
reading, 0.0005 mm per piston reading.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from support import DEFAULT, perturbed

from hybridpm import inverse_kinematics
from hybridpm.analysis.accuracy import error_ellipsoid
from hybridpm.analysis.calibration import (
    NoiseModel,
    calibrate,
    candidate_poses,
    identifiability,
    select_poses,
    whitening,
)
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.model.design import LegGeometry
from hybridpm.model.legs import MOTOR_LEGS
from hybridpm.model.pose import euler_from_matrix, rotation_matrix

NOISE = NoiseModel(0.01, math.radians(0.001), math.radians(0.0005), 0.0005)


def measure(truth, poses, noise, rng):
    """Measured poses and readings of ``truth`` at ``poses`` with Gaussian noise."""
    n = len(poses)
    readings = inverse_kinematics(truth, poses)
    readings += rng.normal(size=(n, 6)) * np.array([noise.motor] * 3 + [noise.piston] * 3)
    measured = poses.copy()
    measured[:, :3] += rng.normal(0.0, noise.position, (n, 3))
    turn = Rotation.from_rotvec(rng.normal(0.0, noise.orientation, (n, 3))).as_matrix()
    measured[:, 3:] = euler_from_matrix(turn @ rotation_matrix(poses))
    return measured, readings


def radial_truth(seed):
    """A perturbed machine with the reference's motor axes (the 42-parameter model)."""
    g = perturbed(DEFAULT, seed).geometry
    return DEFAULT.with_changes(
        geometry=LegGeometry(g.base_points, g.platform_points, None, g.actuator_offsets)
    )


@pytest.mark.parametrize("axes", [False, True])
def test_identification_jacobian_matches_central_differences(axes):
    params = GeometryParameters(DEFAULT, axes)
    values = params.values(perturbed(DEFAULT, 3))
    poses = candidate_poses(DEFAULT, 30, seed=3)
    G = params.jacobian(values, poses)
    for j in range(params.size):
        h = np.zeros(params.size)
        h[j] = 1e-3 if j < 36 or j in (39, 40, 41) else 1e-5
        fd = (params.readings(values + h, poses) - params.readings(values - h, poses)) / (2 * h[j])
        np.testing.assert_allclose(
            G[:, :, j], fd, atol=1e-7 * max(1.0, np.abs(fd).max()), err_msg=params.names[j]
        )


def test_parameters_represent_any_machine_and_the_axial_slide_changes_nothing():
    params = GeometryParameters(DEFAULT, axes=True)
    truth = perturbed(DEFAULT, 8)
    poses = candidate_poses(DEFAULT, 50, seed=8)
    same = params.design(params.values(truth))
    np.testing.assert_allclose(
        inverse_kinematics(same, poses), inverse_kinematics(truth, poses), atol=1e-12
    )
    # Sliding a motor leg's base point along its own axis: the readings do not move.
    g = truth.geometry
    base = np.array(g.base_points)
    base[MOTOR_LEGS] += 37.0 * np.array(g.joint_axes)[MOTOR_LEGS]
    slid = truth.with_changes(
        geometry=LegGeometry(base, g.platform_points, g.joint_axes, g.actuator_offsets)
    )
    np.testing.assert_allclose(
        inverse_kinematics(slid, poses), inverse_kinematics(truth, poses), atol=1e-11
    )
    assert not np.allclose(params.values(slid)[[0, 12, 24]], params.values(truth)[[0, 12, 24]])
    np.testing.assert_allclose(
        params.values(params.canonical(slid)), params.values(params.canonical(truth)), atol=1e-9
    )


@pytest.mark.parametrize("axes, rank", [(False, 39), (True, 45)])
def test_exactly_the_axial_base_coordinates_are_redundant(axes, rank):
    params = GeometryParameters(DEFAULT, axes)
    poses = candidate_poses(DEFAULT, 40, seed=1)
    A = np.matmul(whitening(DEFAULT, poses, NOISE), params.jacobian(params.values(DEFAULT), poses))
    ident = identifiability(params, A.reshape(-1, params.size))
    assert ident.redundant == ("leg1.base.axial", "leg3.base.axial", "leg5.base.axial")
    assert ident.rank == rank == np.linalg.matrix_rank(A.reshape(-1, params.size))
    assert 1 < ident.condition_number < 1e4 and 0 < ident.observability["O3"] < 1


def test_identifiable_parameters_come_back_within_their_standard_errors():
    """12 seeded trials, 50 poses each: |estimate - truth| < 3 standard errors for at least
    95 % of the identifiable parameters of the trials (99.7 % expected), the standard errors
    honest (mean squared normalised error near 1), the rms residual at the noise level."""
    z, ratios = [], []
    for seed in range(12):
        truth = radial_truth(seed)
        poses = candidate_poses(DEFAULT, 50, seed=seed)
        measured, readings = measure(truth, poses, NOISE, np.random.default_rng(100 + seed))
        res = calibrate(DEFAULT, measured, readings, noise=NOISE)
        ident = res.identifiability
        assert ident.redundant == ("leg1.base.axial", "leg3.base.axial", "leg5.base.axial")
        assert np.all(np.isnan(res.std_error[~ident.identifiable]))
        expected = res.parameters.values(res.parameters.canonical(truth))
        z.append(((res.estimate - expected) / res.std_error)[ident.identifiable])
        # Noise level of the pose residual: the pose noise plus the readings' through J.
        ell = error_ellipsoid(truth, poses, NOISE.motor, NOISE.piston)
        level = math.sqrt(
            3 * NOISE.position**2 + np.mean(np.trace(ell.covariance[:, :3, :3], axis1=1, axis2=2))
        )
        ratios.append(res.rms_after["position"] / level)
        assert res.rms_before["position"] > 100 * level
    z = np.concatenate(z)
    assert np.mean(np.abs(z) < 3) >= 0.95
    assert 0.75 < np.mean(z**2) < 1.33
    assert 0.8 < np.mean(ratios) < 1.15 and max(ratios) < 1.3


def test_motor_axes_are_identified_too():
    truth = perturbed(DEFAULT, 11)
    poses = candidate_poses(DEFAULT, 100, seed=11)
    measured, readings = measure(truth, poses, NOISE, np.random.default_rng(11))
    res = calibrate(DEFAULT, measured, readings, axes=True, noise=NOISE)
    params = res.parameters
    z = ((res.estimate - params.values(params.canonical(truth))) / res.std_error)[
        res.identifiability.identifiable
    ]
    assert res.identifiability.rank == 45 and np.max(np.abs(z)) < 4.5
    assert res.rms_after["position"] < 0.05 < res.rms_before["position"]
    # The 42-parameter model cannot absorb tilted axes: its residual stays above the noise.
    worse = calibrate(DEFAULT, measured, readings, noise=NOISE)
    assert worse.rms_after["position"] > 3 * res.rms_after["position"]


def test_a_robust_loss_resists_outliers():
    truth = radial_truth(4)
    poses = candidate_poses(DEFAULT, 60, seed=4)
    measured, readings = measure(truth, poses, NOISE, np.random.default_rng(4))
    measured[[5, 30, 51], :3] += [2.0, -1.5, 3.0]  # three gross tracker errors (mm)
    params = GeometryParameters(DEFAULT)
    expected = params.values(params.canonical(truth))
    plain = calibrate(DEFAULT, measured, readings, noise=NOISE)
    robust = calibrate(DEFAULT, measured, readings, noise=NOISE, loss="soft_l1")
    keep = plain.identifiability.identifiable
    err = [np.linalg.norm((r.estimate - expected)[keep][:36]) for r in (plain, robust)]
    assert err[1] < 0.25 * err[0]


def test_selected_poses_identify_better_than_random_ones():
    candidates = candidate_poses(DEFAULT, 400, seed=2)
    params = GeometryParameters(DEFAULT)
    G = np.matmul(
        whitening(DEFAULT, candidates, NOISE), params.jacobian(params.values(DEFAULT), candidates)
    )

    def scores(idx):
        A = G[idx].reshape(-1, params.size)
        ident = identifiability(params, A)
        B = A[:, ident.identifiable]
        B = B / np.linalg.norm(G[:, :, ident.identifiable].reshape(-1, ident.rank), axis=0)
        return np.linalg.slogdet(B.T @ B)[1], ident.condition_number

    picked = select_poses(DEFAULT, candidates, 15)
    assert len(set(picked.tolist())) == 15
    best = scores(picked)
    rng = np.random.default_rng(0)
    for _ in range(10):
        other = scores(rng.choice(400, 15, replace=False))
        assert best[0] > other[0] and best[1] < other[1]


@pytest.mark.parametrize(
    "change, needle",
    [
        (
            lambda x, q: (x[:6], q[:6]),
            "needs at least 7 measurements for 39 identifiable parameters, got 6",
        ),
        (lambda x, q: (x, q[:-1]), "differ in count"),
        (lambda x, q: (x[:, :5], q), "poses must have shape"),
        (lambda x, q: (x, np.where(q == q[0, 0], np.nan, q)), "finite"),
    ],
)
def test_bad_measurements_are_refused_with_a_clear_message(change, needle):
    poses = candidate_poses(DEFAULT, 20, seed=0)
    x, q = change(poses, inverse_kinematics(DEFAULT, poses))
    with pytest.raises(ValueError, match=needle):
        calibrate(DEFAULT, x, q)
    with pytest.raises(ValueError, match="loss must be one of"):
        calibrate(DEFAULT, poses, inverse_kinematics(DEFAULT, poses), loss="square")
    with pytest.raises(ValueError, match="noise position"):
        NoiseModel(position=-1.0)
    with pytest.raises(ValueError, match="noise piston must be at most 1e\\+09"):
        NoiseModel(piston=1e308)
    with pytest.raises(ValueError, match="noise orientation must be at most 3.14159"):
        NoiseModel(orientation=4.0)
