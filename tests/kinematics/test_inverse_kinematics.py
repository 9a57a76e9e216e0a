"""Closed-form inverse kinematics, leg joints and reachability."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from support import (
    DEFAULT,
    IMIDAS,
    perturbed,
    random_poses,
    reachable_poses,
    zero_length_cases,
)

from hybridpm import Design, inverse_kinematics, leg_joints, reachability
from hybridpm.kinematics.inverse import LIMIT_NAMES, sphere_angles
from hybridpm.model.pose import platform_anchors


def test_imidas_figure_a3_example():
    act = inverse_kinematics(Design(1500, 2000, 4000), [0, 1, 2796, 0, 0, 0])
    assert [f"{v:.2f}" for v in np.degrees(act[:3])] == ["90.00", "89.98", "90.02"]
    assert [f"{v:.2f}" for v in act[3:]] == ["2796.00"] * 3


def test_home_pose_reads_90_degrees_and_the_height():
    for design in (DEFAULT, IMIDAS):
        for h in (0.5 * design.stroke, design.stroke, 1.4 * design.stroke):
            act = inverse_kinematics(design, [0, 0, h, 0, 0, 0])
            np.testing.assert_allclose(act, [np.pi / 2] * 3 + [h] * 3, rtol=1e-15)


def test_vectorised_ik_matches_a_direct_evaluation():
    # An independent evaluation: anchors by matrices, then the reference formulas.
    poses = random_poses(DEFAULT, 200, seed=1)
    act = inverse_kinematics(DEFAULT, poses)
    A = platform_anchors(DEFAULT.platform_points, poses)
    beta = np.radians([90, 210, 330])
    for k, v in enumerate([0, 2, 4]):
        c, s = np.cos(beta[k]), np.sin(beta[k])
        theta = np.arctan2(A[:, v, 2], s * A[:, v, 0] - c * A[:, v, 1])
        np.testing.assert_allclose(act[:, k], theta, rtol=1e-13)
    for k, v in enumerate([1, 3, 5]):
        L = np.linalg.norm(A[:, v] - DEFAULT.base_points[v], axis=1)
        np.testing.assert_allclose(act[:, 3 + k], L, rtol=1e-13)
    for i in (0, 57, 199):
        np.testing.assert_allclose(inverse_kinematics(DEFAULT, poses[i]), act[i], rtol=1e-14)


def test_large_batches_cross_chunks():
    poses = np.repeat(random_poses(DEFAULT, 3), 40000, axis=0)
    act = inverse_kinematics(DEFAULT, poses)
    np.testing.assert_allclose(act[-1], inverse_kinematics(DEFAULT, poses[-1]))


@given(reachable_poses())
def test_leg_model_rebuilds_the_anchors(pose):
    j = leg_joints(DEFAULT, pose)
    a13, a24, a35 = j.T
    beta = np.radians([90, 90, 210, 210, 330, 330])
    c, s = np.cos(beta), np.sin(beta)
    e4 = (
        (np.sin(a24) * np.cos(a13))[:, None] * np.stack([s, -c, 0 * c], 1)
        + (np.sin(a24) * np.sin(a13))[:, None] * np.array([0, 0, 1.0])
        + np.cos(a24)[:, None] * np.stack([c, s, 0 * c], 1)
    )
    A = DEFAULT.base_points + a35[:, None] * e4
    np.testing.assert_allclose(A, platform_anchors(DEFAULT.platform_points, pose), atol=1e-9)
    act = inverse_kinematics(DEFAULT, pose)
    np.testing.assert_allclose(j[[0, 2, 4], 0], act[:3], rtol=1e-12)
    np.testing.assert_allclose(j[[1, 3, 5], 2], act[3:], rtol=1e-12)


def test_reset_pose_is_reachable():
    r = reachability(DEFAULT, DEFAULT.reset_pose)
    assert r.ok.tolist() == [True] and r.reasons(0) == []


def test_reachability_names_each_violation():
    d = DEFAULT
    poses = np.array(
        [
            [0, 0, 3200, 0, 0, 0],  # every piston and passive leg too long
            [0, 0, 800, 0, 0, 0],  # every piston too short
            [0, 0, 2000, 0, 0, 0],  # fine
            [np.nan, 0, 2000, 0, 0, 0],
            [0, 0, 2000, 1.2, 0, 0],  # tilted past the spherical-joint cone
        ]
    )
    r = reachability(d, poses)
    assert r.ok.tolist() == [False, False, True, False, False]
    assert any(t.startswith("Piston 1: 3200.00 is above the maximum 3000.00") for t in r.reasons(0))
    assert any(t.startswith("Leg 1 length") for t in r.reasons(0))
    assert any(t.startswith("Piston 3: 800.00 is below the minimum 1000.00") for t in r.reasons(1))
    assert r.reasons(3) == ["Pose: not finite"]
    assert any("spherical joint" in t for t in r.reasons(4))


def test_motor_and_ujoint_limits():
    d = DEFAULT
    # Shift the platform along +y: leg 1 tilts towards its radial axis, its U-joint
    # angle a24 leaves (30, 150) degrees and motor 1 stays at 90 degrees.
    r = reachability(d, [0, 2000, 1000, 0, 0, 0])
    names = {t.split(":")[0] for t in r.reasons(0)}
    assert "Leg 1 U-joint" in names and "Motor 1" not in names
    # Sideways along the tangent of leg 1 (+x) turns motor 1 down to about 11 degrees.
    r = reachability(d, [1000, 0, 200, 0, 0, 0])
    assert any(
        t.startswith("Motor 1: 11.31 deg is below the minimum 15.00 deg") for t in r.reasons(0)
    )


def test_reachability_tells_which_legs_are_out_of_limits():
    d = DEFAULT
    r = reachability(d, [[1000, 0, 200, 0, 0, 0], [0, 0, 2000, 0, 0, 0], [np.nan] * 6])
    assert r.legs(1).tolist() == [False] * 6
    assert r.legs(2).all()
    bad = r.legs(0)
    # Motor 1 is out of range: leg 1 is flagged, and each flagged leg has a named reason.
    assert bad[0]
    reasons = " ".join(r.reasons(0))
    for v in np.flatnonzero(bad):
        assert f"Leg {v + 1} " in reasons or any(
            name in reasons for name in (f"Motor {v // 2 + 1}", f"Piston {v // 2 + 1}")
        )


def test_reachability_reads_the_same_actuator_values_as_the_ik():
    # reachability derives the actuators from the leg vectors; they must equal the IK's.
    rng = np.random.default_rng(9)
    poses = DEFAULT.reset_pose + rng.uniform(-1, 1, (500, 6)) * [900, 900, 1500, 1.0, 1.0, 3.0]
    r = reachability(DEFAULT, poses)
    np.testing.assert_allclose(
        r._values[:, :6], inverse_kinematics(DEFAULT, poses), rtol=1e-12, atol=1e-12
    )
    assert 0 < r.ok.sum() < len(poses)


def test_limits_hold_the_values_and_ranges_of_the_violated_limits():
    design = perturbed(DEFAULT, 9)
    rng = np.random.default_rng(5)
    poses = design.reset_pose + rng.uniform(-1, 1, (200, 6)) * [900, 900, 1500, 0.6, 0.6, 1.5]
    reach = reachability(design, poses)
    bounds = design.derived.limit_bounds
    assert not reach.ok.all() and reach.ok.any()
    for i in range(len(poses)):
        found = reach.limits(i)
        assert [v.name for v in found] == [n for n, m in reach.violations.items() if m[i]]
        assert [v.reason() for v in found] == reach.reasons(i)
        for v in found:
            col = LIMIT_NAMES.index(v.name)
            assert (v.low, v.high) == tuple(bounds[:, col])
            assert not v.low <= v.value <= v.high
            shown = v.as_dict()
            scale = np.degrees(1.0) if v.angle else 1.0
            assert shown["value"] == pytest.approx(v.value * scale, rel=1e-11)
            assert shown["allowed"] == pytest.approx([v.low * scale, v.high * scale], rel=1e-11)
    assert reach.limits(int(np.flatnonzero(reach.ok)[0])) == []


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_legs_of_zero_length_violate_their_cone_without_warnings():
    # The congruent platform in the base plane: every leg has zero length.
    reach = reachability(DEFAULT, np.zeros(6))
    cones = [v for v in reach.limits(0) if v.name.endswith("spherical joint")]
    assert len(cones) == 6 and all(np.isnan(v.value) for v in cones)
    assert cones[0].reason() == "Leg 1 spherical joint: undefined (the leg has zero length)"
    assert np.isnan(sphere_angles(DEFAULT, np.zeros(6))).all()


@settings(max_examples=30, deadline=None)
@given(zero_length_cases())
def test_a_leg_of_zero_length_is_reported_violating_without_warnings(case):
    design, leg, pose = case
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        reach = reachability(design, np.stack([pose, design.reset_pose]))
        cones = sphere_angles(design, pose)
    assert not reach.ok[0] and reach.ok[1]
    assert reach.legs(0)[leg] and reach.violations[f"Leg {leg + 1} spherical joint"][0]
    assert np.isnan(cones[leg])
    assert f"Leg {leg + 1} spherical joint: undefined (the leg has zero length)" in reach.reasons(0)
