"""Limits model: segment distances, leg interference, named reasons, lean vs detailed path."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from support import DEFAULT, IMIDAS, perturbed, zero_length_cases

from hybridpm import Design
from hybridpm.analysis.interference import LEG_PAIRS, leg_clearances, segment_distance
from hybridpm.analysis.limits import check_limits, default_leg_radius, stewart_counterpart
from hybridpm.analysis.reachable import (
    LimitBounds,
    limit_bounds_of,
    reachable_grid,
    reachable_mask,
    reachable_positions,
)
from hybridpm.model.pose import platform_anchors

coords = st.floats(-10.0, 10.0)
points = st.tuples(coords, coords, coords).map(np.array)


def _brute_distance(p0, p1, q0, q1, n=401):
    s = np.linspace(0.0, 1.0, n)
    P = p0 + s[:, None] * (p1 - p0)
    Q = q0 + s[:, None] * (q1 - q0)
    return np.min(np.linalg.norm(P[:, None] - Q[None], axis=-1))


@settings(max_examples=150, deadline=None)
@given(points, points, points, points)
@example(  # nearly parallel, touching at an end: found by hypothesis
    p0=np.array([0.0, 0.0, 1e-08]),
    p1=np.array([0.0, -2.0, 0.0]),
    q0=np.array([0.0, 0.0, 1e-08]),
    q1=np.array([0.0, -1.0, 0.0]),
)
def test_segment_distance_matches_dense_sampling(p0, p1, q0, q1):
    if np.linalg.norm(p1 - p0) < 1e-3 or np.linalg.norm(q1 - q0) < 1e-3:
        return
    d = segment_distance(p0, p1, q0, q1)
    brute = _brute_distance(p0, p1, q0, q1)
    # The sampled minimum is an upper bound, within half a sample step of each segment.
    step = (np.linalg.norm(p1 - p0) + np.linalg.norm(q1 - q0)) / 400
    assert d <= brute + 1e-9
    assert brute - d <= step
    assert segment_distance(q1, q0, p1, p0) == pytest.approx(d, abs=1e-9)


def test_segment_distance_special_cases():
    o, x, y, z = np.zeros(3), np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]
    # Crossing segments, parallel overlapping, parallel disjoint (end to end), skew.
    assert segment_distance(-x, x, -y, y) == pytest.approx(0.0, abs=1e-12)
    assert segment_distance(o, 2 * x, x + y, 3 * x + y) == pytest.approx(1.0)
    assert segment_distance(o, x, 3 * x + 4 * y, 5 * x + 4 * y) == pytest.approx(math.hypot(2, 4))
    assert segment_distance(-x, x, z - y, z + y) == pytest.approx(1.0)
    # Closest point at an end of one segment only: the end (1, 0, 0) to the line x = 2.
    assert segment_distance(o, x, 2 * x - y, 2 * x + y) == pytest.approx(1.0)
    batch = segment_distance(
        np.stack([o, o]), np.stack([x, x]), np.stack([y, 2 * y]), np.stack([x + y, x + 2 * y])
    )
    np.testing.assert_allclose(batch, [1.0, 2.0])
    with pytest.raises(ValueError, match="positive length"):
        segment_distance(o, o, x, y)


def _pose_along(direction, length):
    """Identity orientation, platform origin at ``length`` along ``direction``: every leg
    of a congruent design is then the same vector."""
    u = np.asarray(direction, float) / np.linalg.norm(direction)
    return np.concatenate([length * u, np.zeros(3)])


def test_parallel_legs_have_their_offset_as_clearance():
    # At orientation 0 every leg equals t; legs 1 and 2 are offset by (rb - ra) along the
    # radial axis (0, 1, 0), so their distance is (rb - ra) sin(angle(t, y)).
    pose = _pose_along([0.0, 1.0, 1.0], 2000.0)
    clear = leg_clearances(DEFAULT, pose)
    k = LEG_PAIRS.index((0, 1))
    assert clear[k] == pytest.approx(500.0 * math.sin(math.radians(45.0)), rel=1e-12)
    # Legs 1 and 3 (inner radius, 120 degrees apart): offset sqrt(3) ra, horizontal.
    off = DEFAULT.base_points[2] - DEFAULT.base_points[0]
    u = pose[:3] / np.linalg.norm(pose[:3])
    perp = np.linalg.norm(off - (off @ u) * u)
    assert clear[LEG_PAIRS.index((0, 2))] == pytest.approx(perp, rel=1e-12)


def test_two_constructed_colliding_legs_are_named():
    pose = _pose_along([0.0, 1.0, 1.0], 2000.0)  # legs 1-2 at 353.55 apart
    report = check_limits(DEFAULT, pose, leg_radius=200.0)
    assert report.ok.tolist() == [False]
    assert list(report.violations) == ["Legs 1-2 collide"]
    (reason,) = report.reasons(0)
    assert reason.startswith(
        "Legs 1-2 collide: axis distance 353.55 is below 2 x leg radius 400.00"
    )
    # Thinner legs clear each other; the joint limits are all fine at this pose.
    assert check_limits(DEFAULT, pose, leg_radius=170.0).ok.tolist() == [True]
    assert not reachable_mask(DEFAULT, pose, leg_radius=200.0)
    assert reachable_mask(DEFAULT, pose, leg_radius=170.0)


def test_yaw_turn_makes_the_leg_pairs_of_each_branch_collide():
    # Pure yaw psi at height h: legs v, v+1 of a branch run between the same two rays, so
    # at every height their points are (rb - ra) cos(psi/2) apart at closest.
    d = IMIDAS
    radius = default_leg_radius(d)
    psi = 2 * math.acos(2 * radius / (d.outer_radius - d.inner_radius))
    for sign in (1, -1):
        pose = np.array([0, 0, d.stroke, 0, 0, sign * (psi + 1e-3)])
        report = check_limits(d, pose)
        assert sorted(report.violations) == [
            "Legs 1-2 collide",
            "Legs 3-4 collide",
            "Legs 5-6 collide",
        ]
        assert check_limits(d, pose - [0, 0, 0, 0, 0, sign * 2e-3]).ok[0]
    clear = leg_clearances(d, [0, 0, d.stroke, 0, 0, 1.0])
    for pair in ((0, 1), (2, 3), (4, 5)):
        assert clear[LEG_PAIRS.index(pair)] == pytest.approx(500 * math.cos(0.5), rel=1e-9)


def test_joint_limit_reasons_on_constructed_poses():
    d = DEFAULT
    report = check_limits(
        d, [[0, 0, 3200, 0, 0, 0], [0, 0, 2000, 1.2, 0, 0], [np.nan, 0, 0, 0, 0, 0]]
    )
    assert report.ok.tolist() == [False, False, False]
    assert any(
        r.startswith("Piston 1: 3200.00 is above the maximum 3000.00") for r in report.reasons(0)
    )
    assert any("spherical joint" in r for r in report.reasons(1))
    assert report.reasons(2) == ["Pose: not finite"]
    assert not np.any(reachable_mask(d, [[0, 0, 3200, 0, 0, 0], [np.nan, 0, 0, 0, 0, 0]]))


def test_stewart_counterpart_drops_the_motor_limit_and_renames_lengths():
    s = stewart_counterpart(DEFAULT)
    assert s.motor_range == (-math.pi, math.pi)
    assert s.leg_length_range == DEFAULT.piston_range
    assert np.array_equal(s.base_points, DEFAULT.base_points)
    # A narrow motor range binds on a sideways shift; the Stewart platform has no motors.
    d = DEFAULT.with_changes(motor_range=(math.radians(85), math.radians(95)))
    pose = np.array([400.0, 0, 2000, 0, 0, 0])
    hybrid = check_limits(d, pose)
    assert not hybrid.ok[0] and all(name.startswith("Motor") for name in hybrid.violations)
    assert check_limits(d, pose, stewart=True).ok[0]
    assert reachable_mask(d, pose, stewart=True) and not reachable_mask(d, pose)
    high = check_limits(DEFAULT, [0, 0, 3200, 0, 0, 0], stewart=True)
    assert sorted(n for n in high.violations if "length" in n) == [
        f"Leg {v} length" for v in range(1, 7)
    ]
    assert not any(n.startswith("Piston") for n in high.violations)


def _random_poses(n, seed, design=DEFAULT, spread=0.4):
    rng = np.random.default_rng(seed)
    s = design.stroke
    poses = np.zeros((n, 6))
    poses[:, :3] = rng.uniform([-1.3 * s, -1.3 * s, 0.2 * s], [1.3 * s, 1.3 * s, 1.6 * s], (n, 3))
    poses[:, 3:] = rng.uniform(-spread, spread, (n, 3))
    return poses


@pytest.mark.parametrize("design", [DEFAULT, IMIDAS], ids=["default", "imidas"])
@pytest.mark.parametrize("stewart", [False, True])
def test_lean_path_agrees_with_detailed_path(design, stewart):
    poses = _random_poses(20000, seed=3, design=design)
    detailed = check_limits(design, poses, stewart=stewart)
    lean = reachable_mask(design, poses, stewart=stewart)
    assert np.array_equal(lean, detailed.ok)
    # Every failure is explained, and only failures are.
    explained = np.zeros(len(poses), dtype=bool)
    for mask in detailed.violations.values():
        explained |= mask
    assert np.array_equal(explained, ~detailed.ok)
    assert detailed.ok.any() and (~detailed.ok).any()
    # Interference is exercised: some poses fail on collisions alone.
    collide = np.zeros(len(poses), dtype=bool)
    for name, mask in detailed.violations.items():
        if "collide" in name:
            collide |= mask
    assert collide.any()


def test_constant_orientation_path_agrees_with_pose_path():
    rng = np.random.default_rng(5)
    pts = rng.uniform([-4000, -4000, 0], [4000, 4000, 6000], (20000, 3))
    for rpy in ([0, 0, 0], [0.2, -0.1, 0.7], [0.0, 0.0, 2.0]):
        poses = np.concatenate([pts, np.broadcast_to(rpy, pts.shape)], axis=1)
        fast = reachable_positions(IMIDAS, rpy, pts)
        assert np.array_equal(fast, check_limits(IMIDAS, poses).ok)
        assert fast.any()
    assert reachable_positions(DEFAULT, [0, 0, 0], [0, 0, 2000]) is True


def test_zero_leg_radius_turns_interference_off():
    pose = _pose_along([0.0, 1.0, 1.0], 2000.0)
    report = check_limits(DEFAULT, pose, leg_radius=0.0)
    assert report.ok[0] and report.reasons(0) == []
    assert default_leg_radius(DEFAULT) == pytest.approx(50.0)


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_legs_crossing_in_their_radial_plane_have_clearance_zero_never_nan():
    # Legs 1 and 2 share the radial plane x = 0; rolled about x they cross, and the
    # expanded square of their distance rounds below 0 (found by a search of such poses).
    rng = np.random.default_rng(0)
    poses = np.zeros((2000, 6))
    poses[:, 1], poses[:, 2] = rng.uniform(-500, 1500, 2000), rng.uniform(100, 2500, 2000)
    poses[:, 3] = rng.uniform(2.0, math.pi, 2000)
    gaps = leg_clearances(DEFAULT, poses)[:, LEG_PAIRS.index((0, 1))]
    anchors = platform_anchors(DEFAULT.platform_points, poses)
    base = DEFAULT.base_points
    exact = segment_distance(
        np.broadcast_to(base[0], (2000, 3)),
        anchors[:, 0],
        np.broadcast_to(base[1], (2000, 3)),
        anchors[:, 1],
    )
    assert np.all(np.isfinite(gaps)) and np.sum(gaps == 0.0) > 0
    np.testing.assert_allclose(gaps, exact, atol=1e-3)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, 1.6e9])
def test_bad_leg_radius_is_refused(bad):
    with pytest.raises(ValueError, match="leg_radius"):
        check_limits(DEFAULT, DEFAULT.reset_pose, leg_radius=bad)
    with pytest.raises(ValueError, match="leg_radius"):
        reachable_mask(DEFAULT, DEFAULT.reset_pose, leg_radius=bad)


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="poses"):
        reachable_mask(DEFAULT, np.zeros((3, 5)))
    with pytest.raises(ValueError, match="positions"):
        reachable_positions(DEFAULT, [0, 0, 0], np.zeros((3, 2)))
    with pytest.raises(ValueError, match="orientation"):
        reachable_positions(DEFAULT, [0, 0], [0, 0, 2000])


def test_non_congruent_platform_is_handled():
    d = Design(1000, 1500, 2000, platform_inner_radius=400, platform_outer_radius=700)
    poses = _random_poses(5000, seed=9, design=d)
    assert np.array_equal(reachable_mask(d, poses), check_limits(d, poses).ok)


def test_grid_path_agrees_with_point_path():
    axes = [np.linspace(-4000, 4000, 23), np.linspace(-3500, 3900, 19), np.linspace(0, 6000, 17)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    for rpy, radius in (([0.2, -0.1, 0.7], None), ([0, 0, 0], 150.0), ([0.1, 0.3, -1.0], 0.0)):
        grid = reachable_grid(IMIDAS, rpy, axes, radius)
        assert grid.shape == (23, 19, 17)
        assert np.array_equal(grid.reshape(-1), reachable_positions(IMIDAS, rpy, pts, radius))
        assert grid.any() and not grid.all()
    with pytest.raises(ValueError, match="axes"):
        reachable_grid(IMIDAS, [0, 0, 0], [np.zeros(3), np.zeros(3)])


def _point_segment_distance(x, a, b):
    """Distance from point x to the segment a-b, by projection (independent of Ericson)."""
    d = b - a
    s = np.clip(np.dot(x - a, d) / np.dot(d, d), 0.0, 1.0) if np.dot(d, d) > 0 else 0.0
    return np.linalg.norm(a + s * d - x)


@settings(max_examples=30, deadline=None)
@given(zero_length_cases())
def test_a_leg_of_zero_length_is_a_point_for_interference(case):
    design, _, pose = case
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gaps = leg_clearances(design, pose)
        report = check_limits(design, pose)
    A = platform_anchors(design.platform_points, pose)
    B = design.base_points
    for k, (i, j) in enumerate(LEG_PAIRS):
        if np.array_equal(A[i], B[i]):
            expected = _point_segment_distance(B[i], B[j], A[j])
        elif np.array_equal(A[j], B[j]):
            expected = _point_segment_distance(B[j], B[i], A[i])
        else:
            expected = segment_distance(B[i], A[i], B[j], A[j])
        assert gaps[k] == pytest.approx(expected, rel=1e-9, abs=1e-9)
    assert not report.ok[0]


@pytest.mark.parametrize("design", [DEFAULT, perturbed(DEFAULT, 2)])
def test_the_kept_limit_bounds_are_a_fresh_builds_and_read_only(design):
    radius = default_leg_radius(design)
    kept, fresh = limit_bounds_of(design, radius), LimitBounds(design, radius)
    assert limit_bounds_of(design, radius) is kept
    assert vars(kept).keys() == vars(fresh).keys()
    for name, value in vars(fresh).items():
        got = vars(kept)[name]
        for a, b in zip(*(v if isinstance(v, tuple) else (v,) for v in (got, value)), strict=True):
            if isinstance(b, np.ndarray):
                np.testing.assert_array_equal(a, b, err_msg=name)
                with pytest.raises(ValueError, match="read-only"):
                    a[...] = 0
            else:
                assert a == b, name
