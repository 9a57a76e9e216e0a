"""Tolerance analysis: the first-order route against exact FK, the error ellipsoid, brute force."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest
from support import DEFAULT, perturbed

from hybridpm.analysis import tolerance
from hybridpm.analysis.accuracy import error_ellipsoid
from hybridpm.analysis.calibration import candidate_poses
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.analysis.tolerance import (
    MAX_SAMPLES,
    combine,
    exact_pose_errors,
    sensitivity_matrix,
    tolerance_batch,
    tolerance_samples,
    tolerance_study,
    tolerance_vector,
)
from hybridpm.engine import Cancelled
from hybridpm.model.toolframe import ToolFrame

PARAMS = GeometryParameters(DEFAULT)
POSES = candidate_poses(DEFAULT, 3, seed=5)
TOL = tolerance_vector(
    PARAMS, base=0.5, platform=0.5, motor_offset=math.radians(0.05), piston_offset=0.2
)


def _cov(errors):
    """Covariance (P, 6, 6) of errors (M, P, 6) about their mean."""
    c = errors - errors.mean(axis=0)
    return np.einsum("mpi,mpj->pij", c, c) / len(errors)


def _relative(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


@pytest.mark.parametrize("axes, tool", [(False, None), (True, ToolFrame((30.0, -20.0, 250.0)))])
def test_first_order_errors_agree_with_exact_fk_to_second_order(axes, tool):
    params = GeometryParameters(DEFAULT, axes)
    tol = tolerance_vector(
        params, base=0.5, platform=0.5, motor_offset=1e-3, piston_offset=0.2, axis=1e-3
    )
    dev = tolerance_samples(tol, 16, seed=1)
    S = sensitivity_matrix(params, POSES, tool)
    gaps = []
    for scale in (1.0, 0.1):
        exact = exact_pose_errors(DEFAULT, POSES, scale * dev, axes=axes, tool=tool)
        linear = np.einsum("pin,mn->mpi", S, scale * dev)
        gaps.append(_relative(linear, exact))
    assert gaps[0] < 0.02 and 0.05 < gaps[1] / gaps[0] < 0.2  # the gap shrinks like the scale


def test_monte_carlo_covariance_converges_to_the_first_order_ellipsoid():
    """Two gaps close: the nonlinearity (exact FK against the first-order errors of the same
    samples) shrinks with the tolerances, the sampling error with the samples."""
    dev = tolerance_samples(TOL, 128, seed=2)
    S = sensitivity_matrix(PARAMS, POSES)
    first_order = S @ np.diag(TOL**2) @ np.swapaxes(S, 1, 2)
    same_samples = _cov(np.einsum("pin,mn->mpi", S, dev))
    nonlinear = []
    for scale in (4.0, 0.04):
        exact = _cov(exact_pose_errors(DEFAULT, POSES, scale * dev)) / scale**2
        nonlinear.append(_relative(exact, same_samples))
    assert nonlinear[0] > 25 * nonlinear[1] and nonlinear[1] < 1e-3  # like the scale
    sampling = [_relative(same_samples, first_order)]
    many = tolerance_batch(DEFAULT, POSES, tolerance_samples(TOL, 1 << 14, seed=3))
    sampling.append(_relative(many.covariance, first_order))
    assert sampling[1] < 0.25 * sampling[0] and sampling[1] < 0.01
    assert _relative(exact, first_order) < 0.05


def test_actuator_offsets_alone_give_the_accuracy_error_ellipsoid():
    sigma_m, sigma_p = math.radians(0.01), 0.01
    tol = tolerance_vector(PARAMS, motor_offset=sigma_m, piston_offset=sigma_p)
    batch = tolerance_batch(DEFAULT, POSES, tolerance_samples(tol, 1 << 14, seed=4))
    ellipsoid = error_ellipsoid(DEFAULT, POSES, sigma_m, sigma_p)
    assert _relative(batch.covariance, ellipsoid.covariance) < 0.01
    exact = exact_pose_errors(DEFAULT, POSES, tolerance_samples(tol, 128, seed=5))
    assert _relative(_cov(exact), ellipsoid.covariance) < 0.1


def test_batch_statistics_match_a_brute_force_and_combine_splits_exactly():
    design = perturbed(DEFAULT, 2)
    params = GeometryParameters(design)
    poses = candidate_poses(design, 7, seed=7)
    dev = tolerance_samples(
        tolerance_vector(params, base=0.1, piston_offset=0.05), 1000, "uniform", seed=6
    )
    batch = tolerance_batch(design, poses, dev)
    errors = np.einsum("pin,mn->mpi", sensitivity_matrix(params, poses), dev)
    pos, rot = np.linalg.norm(errors[..., :3], axis=2), np.linalg.norm(errors[..., 3:], axis=2)
    np.testing.assert_allclose(
        batch.position_pct, np.percentile(pos, 95, axis=0, method="inverted_cdf"), rtol=1e-5
    )
    np.testing.assert_allclose(batch.orientation_max, rot.max(axis=0), rtol=1e-5)
    np.testing.assert_allclose(batch.worst_position, pos.max(axis=1), rtol=1e-5)
    np.testing.assert_allclose(
        batch.covariance, _cov(errors), rtol=1e-9, atol=1e-12 * np.abs(batch.covariance).max()
    )
    parts = [
        tolerance_batch(design, poses[s], dev) for s in (slice(0, 2), slice(2, 3), slice(3, 7))
    ]
    joined, whole = combine(params.names, parts), combine(params.names, [batch])
    # Single-precision products may round differently by chunk: agreement to 1e-6.
    np.testing.assert_allclose(
        joined.batch.worst_orientation, whole.batch.worst_orientation, rtol=1e-6
    )
    np.testing.assert_allclose(joined.batch.position_pct, whole.batch.position_pct, rtol=1e-6)
    np.testing.assert_allclose(joined.position_pct, whole.position_pct, rtol=1e-6)
    assert [s["name"] for s in joined.sensitivities] == [s["name"] for s in whole.sensitivities]


def test_sensitivities_name_the_tolerance_that_matters():
    tol = tolerance_vector(PARAMS, base=0.01, overrides={"leg4.platform.z": 1.0})
    result = tolerance_study(DEFAULT, POSES, tol, 512)
    top = result.sensitivities[0]
    assert top["name"] == "leg4.platform.z" and top["position_share"] > 0.9
    assert math.isclose(sum(s["position_share"] for s in result.sensitivities), 1.0)
    axial = next(s for s in result.sensitivities if s["name"] == "leg1.base.axial")
    assert axial["position_share"] < 1e-20  # no reading sees it


def test_study_validates_its_route_and_reports_the_task_statistics():
    poses = candidate_poses(DEFAULT, 40, seed=9)
    result = tolerance_study(DEFAULT, poses, TOL, 2048, validate=8, seed=1)
    assert result.validation["samples"] == 8 and result.validation["max_difference"] < 0.02
    assert result.position_worst >= result.position_pct > np.median(result.batch.position_pct)
    assert result.position_pct == np.percentile(result.batch.worst_position, 95)


def test_samples_are_deterministic_and_shaped():
    a = tolerance_samples(TOL, 1000, "uniform", seed=3)
    assert a.shape == (1000, 42) and np.array_equal(
        a, tolerance_samples(TOL, 1000, "uniform", seed=3)
    )
    assert np.all(np.abs(a) <= TOL)
    b = tolerance_samples(TOL, 4096, seed=3)
    np.testing.assert_allclose(b.std(axis=0), TOL, rtol=0.02)


@pytest.mark.parametrize(
    "call, needle",
    [
        (lambda: tolerance_samples(TOL, 10, "gamma"), "distribution must be"),
        (lambda: tolerance_samples(TOL, MAX_SAMPLES + 1), "samples must be an integer in 1.."),
        (
            lambda: tolerance_vector(PARAMS, overrides={"leg9.base.x": 1}),
            "unknown parameter 'leg9.base.x'",
        ),
        (lambda: tolerance_vector(PARAMS, base=-1.0), "tolerances must be finite"),
        (
            lambda: tolerance_vector(PARAMS, platform=1e30),
            "tolerance of leg1.platform.x must be at most 1500, the outer platform radius",
        ),
        (
            lambda: tolerance_vector(PARAMS, motor_offset=1.0),
            "tolerance of motor1.offset must be at most 0.785398 rad",
        ),
        (
            lambda: tolerance_batch(DEFAULT, POSES, np.zeros((5, 41))),
            r"samples must have shape \(M, 42\)",
        ),
    ],
)
def test_bad_input_names_the_field(call, needle):
    with pytest.raises(ValueError, match=needle):
        call()


STUDY = dict(distribution="uniform", seed=4)


def _fields(result):
    batch = result.batch
    return {
        "per_pose": [batch.position_pct, batch.orientation_max, batch.mean, batch.covariance],
        "per_sample": [batch.worst_position, batch.worst_orientation],
        "shares": [[s["position_share"] for s in result.sensitivities]],
    }


def test_a_study_in_chunks_on_the_engine_is_the_study_in_one_batch(monkeypatch):
    # Chunks of 2 poses: 256 samples x 2 poses.
    monkeypatch.setattr(tolerance, "BATCH_PAIRS", 512)
    poses = candidate_poses(DEFAULT, 7, seed=2)
    calls = []
    chunked = tolerance_study(
        DEFAULT, poses, TOL, 256, **STUDY, progress=lambda *a: calls.append(a)
    )
    assert calls == [(2, 7), (4, 7), (6, 7), (7, 7)]
    # Independent route: every pose and every sample in one batch.
    dev = tolerance_samples(TOL, 256, **STUDY)
    whole = combine(PARAMS.names, [tolerance_batch(DEFAULT, poses, dev)])
    for kind, values in _fields(chunked).items():
        for got, expected in zip(values, _fields(whole)[kind], strict=True):
            np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-15, err_msg=kind)
    assert [s["name"] for s in chunked.sensitivities] == [s["name"] for s in whole.sensitivities]
    # The validation's few samples are the first of the study's.
    np.testing.assert_array_equal(tolerance_samples(TOL, 5, **STUDY), dev[:5])


def test_a_study_stops_when_cancelled_or_when_its_progress_raises(monkeypatch):
    monkeypatch.setattr(tolerance, "BATCH_PAIRS", 512)
    poses = candidate_poses(DEFAULT, 7, seed=2)
    token = threading.Event()
    seen = []

    def progress(done, total):
        seen.append(done)
        token.set()

    with pytest.raises(Cancelled):
        tolerance_study(DEFAULT, poses, TOL, 256, progress=progress, cancel=token)
    assert seen == [2]

    class Stop(Exception):
        pass

    def stop(done, total):
        raise Stop

    with pytest.raises(Stop):
        tolerance_study(DEFAULT, poses, TOL, 256, progress=stop)


def test_a_local_cluster_gives_the_serial_result_exactly(monkeypatch, local_engine):
    monkeypatch.setattr(tolerance, "BATCH_PAIRS", 2048)
    design = perturbed(DEFAULT, 3)
    params = GeometryParameters(design)
    tol = tolerance_vector(params, base=0.05, piston_offset=0.02)
    poses = candidate_poses(design, 9, seed=1)
    serial = tolerance_study(design, poses, tol, 512, seed=6, validate=4)
    assert not local_engine.serial
    local = tolerance_study(design, poses, tol, 512, seed=6, validate=4, engine=local_engine)
    for kind, values in _fields(local).items():
        for got, expected in zip(values, _fields(serial)[kind], strict=True):
            np.testing.assert_array_equal(got, expected, err_msg=kind)
    assert local.validation == serial.validation
