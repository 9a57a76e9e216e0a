"""Workspaces, yaw and tilt ranges, accuracy, the Stewart counterpart, design study, CLI.  Over
400 lines: its tests share workspaces and tilt ranges computed once for the module."""

import csv
import json
import math

import numpy as np
import pytest
import trimesh
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from support import DEFAULT, IMIDAS, random_poses

from hybridpm import Design, forward_kinematics, inverse_kinematics
from hybridpm.analysis import orientation
from hybridpm.analysis.accuracy import (
    dexterity,
    error_ellipsoid,
    stewart_forward_jacobian,
    stewart_inverse_jacobian,
    stewart_inverse_kinematics,
)
from hybridpm.analysis.limits import check_limits, default_leg_radius
from hybridpm.analysis.orientation import orientation_workspace, tilt_limits, tilt_poses, yaw_range
from hybridpm.analysis.study import STUDY_COLUMNS, design_study
from hybridpm.analysis.workspace import BISECTION_STEPS, constant_orientation_workspace, search_box
from hybridpm.analysis.workspace_surface import workspace_surface
from hybridpm.cli.main import main
from hybridpm.model.pose import euler_from_matrix, platform_anchors, rotation_matrix

# At orientation 0 every leg of a congruent design is the vector t, so the workspace is
# the set of t with |t| in the piston range and t within the 60 degree spherical-joint
# cone about z (which also keeps every U-joint within 30..150 degrees and every motor
# within 30..150 degrees): a spherical shell sector of volume (2 pi / 3)(1 - cos 60)
# (Lmax^3 - Lmin^3), bounded by |x|, |y| <= Lmax sin 60 and Lmin cos 60 <= z <= Lmax.
SHELL_VOLUME = 2 * math.pi / 3 * (1 - math.cos(math.pi / 3)) * (3000.0**3 - 1000.0**3)
SHELL_BOUNDS = np.array(
    [[-3000 * math.sin(math.pi / 3), 3000 * math.sin(math.pi / 3)]] * 2 + [[500.0, 3000.0]]
)


@pytest.fixture(scope="module")
def shell():
    return {n: constant_orientation_workspace(DEFAULT, resolution=n) for n in (12, 24, 40)}


def test_known_volume_and_bounds_within_the_estimates(shell):
    for n, ws in shell.items():
        assert abs(ws.volume - SHELL_VOLUME) <= ws.volume_error, n
        # The bounds are refined far below the cell size.
        np.testing.assert_allclose(ws.bounds, SHELL_BOUNDS, atol=0.01 * ws.cell.min())
    np.testing.assert_allclose(search_box(DEFAULT), SHELL_BOUNDS, rtol=1e-12)


@pytest.mark.parametrize("design, orientation", [(DEFAULT, None), (IMIDAS, (0.2, -0.1, 0.3))])
def test_unrefined_bounds_are_those_of_the_boundary_points_and_nothing_else_changes(
    shell, design, orientation
):
    n = 24 if orientation is None else 12
    refined = (
        shell[n] if orientation is None else constant_orientation_workspace(design, orientation, n)
    )
    rough = constant_orientation_workspace(design, refined.orientation, n, refine_bounds=False)
    assert (rough.volume, rough.volume_error) == (refined.volume, refined.volume_error)
    for name in ("inside", "lower", "upper", "box"):
        np.testing.assert_array_equal(getattr(rough, name), getattr(refined, name))
    ends = rough.surface
    np.testing.assert_array_equal(rough.bounds, np.stack([ends.min(0), ends.max(0)], axis=1))
    # Reachable points: inside the refined bounds, and by at most about a cell.
    inward = np.stack([rough.bounds[:, 0] - refined.bounds[:, 0],
                       refined.bounds[:, 1] - rough.bounds[:, 1]], axis=1)  # fmt: skip
    assert np.all(inward >= -1e-9 * design.outer_radius)
    assert np.all(inward <= 1.5 * refined.cell[:, None])


def test_volume_converges_as_the_resolution_rises(shell):
    errors = [abs(ws.volume - SHELL_VOLUME) for ws in shell.values()]
    estimates = [ws.volume_error for ws in shell.values()]
    assert estimates[0] > estimates[1] > estimates[2]
    assert errors[2] < errors[0] / 3
    assert errors[2] / SHELL_VOLUME < 1e-3
    # The refinement is what makes it accurate: raw node counting is much further off.
    ws = shell[24]
    assert abs(ws.grid_volume - SHELL_VOLUME) > 3 * abs(ws.volume - SHELL_VOLUME)


def test_volume_independent_of_the_radii_at_orientation_zero():
    # Same shell for any congruent design with the same stroke, as long as legs do not touch.
    ws = constant_orientation_workspace(Design(600, 2200, 2000), resolution=16)
    ref = constant_orientation_workspace(DEFAULT, resolution=16)
    assert ws.volume == pytest.approx(ref.volume, rel=1e-12)


def test_collision_cones_cut_the_shell_by_their_solid_angle():
    # Thick legs: at orientation 0 legs v, v+1 of a branch are parallel, (rb - ra) apart
    # along their radial axis, so they collide when sin(angle(t, radial)) < 2 rho / 500.
    # The volume is (Lmax^3 - Lmin^3)/3 times the solid angle of the directions within
    # 60 degrees of z and outside the three double cones about the radial axes (90, 210,
    # 330 degrees).  At polar angle p a direction lies in a cone where |sin p cos(a - beta)| > c:
    # an arc of half-width acos(c / sin p) about beta and beta + pi, six arcs 60 degrees
    # apart, so the free azimuth is 2 pi - 12 acos(c / sin p) until they overlap.
    rho = 200.0
    c = math.sqrt(1.0 - (2 * rho / 500.0) ** 2)
    touching = math.asin(c)  # nearer to z, no direction meets a cone

    def free_azimuth(p: float) -> float:
        return max(0.0, 2 * math.pi - 12 * math.acos(c / math.sin(p)))

    cut, _ = quad(lambda p: free_azimuth(p) * math.sin(p), touching, math.pi / 3, epsabs=1e-13)
    solid = 2 * math.pi * (1 - math.cos(touching)) + cut
    exact = solid * (3000.0**3 - 1000.0**3) / 3
    ws = constant_orientation_workspace(DEFAULT, resolution=32, leg_radius=rho)
    assert abs(ws.volume - exact) <= ws.volume_error
    assert ws.volume < 0.9 * SHELL_VOLUME


@pytest.fixture(scope="module")
def tilted():
    return constant_orientation_workspace(IMIDAS, (0.15, -0.1, 0.6), resolution=20)


def test_reported_inside_nodes_pass_and_outside_nodes_fail_the_detailed_check(tilted):
    ws = tilted
    grid = np.stack(np.meshgrid(*ws.axes, indexing="ij"), axis=-1).reshape(-1, 3)
    poses = np.concatenate([grid, np.broadcast_to(ws.orientation, grid.shape)], axis=1)
    report = check_limits(IMIDAS, poses)
    assert np.array_equal(report.ok, ws.inside.reshape(-1))
    assert 0.05 < ws.inside.mean() < 0.95


def test_boundary_points_just_inside_pass_and_just_outside_fail(tilted):
    ws = tilted
    half = 0.5 * ws.cell[2] * 2.0**-BISECTION_STEPS
    for ends, into in ((ws.lower, 1.0), (ws.upper, -1.0)):
        inner = ends + [0, 0, into * half]
        outer = ends - [0, 0, into * half]
        for pts, expected in ((inner, True), (outer, False)):
            poses = np.concatenate([pts, np.broadcast_to(ws.orientation, pts.shape)], axis=1)
            assert np.all(check_limits(IMIDAS, poses).ok == expected)
    lo, hi = ws.bounds.T
    assert np.all(ws.surface >= lo - 1e-9) and np.all(ws.surface <= hi + 1e-9)


@pytest.mark.parametrize(
    "design",
    [IMIDAS, Design(1500, 2000, 4000, platform_inner_radius=700, platform_outer_radius=1200)],
    ids=["imidas", "smaller-platform"],
)
def test_every_reachable_pose_lies_in_the_search_box(design):
    # The box is derived from leg lengths and cones; any reachable pose found at random
    # must lie inside it.
    rng = np.random.default_rng(2)
    rpy = np.array([0.3, 0.2, -0.4])
    pts = rng.uniform(-6000, 6000, (200000, 3)) * [1, 1, 0.5] + [0, 0, 3000]
    poses = np.concatenate([pts, np.broadcast_to(rpy, pts.shape)], axis=1)
    ok = check_limits(design, poses).ok
    box = search_box(design, rpy)
    assert ok.sum() > 100
    assert np.all((pts[ok] >= box[:, 0]) & (pts[ok] <= box[:, 1]))


def test_unreachable_orientation_gives_an_empty_workspace():
    ws = constant_orientation_workspace(DEFAULT, (1.4, 0.0, 0.0), resolution=8)
    assert ws.volume == 0.0 and ws.volume_error == 0.0
    assert np.all(np.isnan(ws.bounds)) and len(ws.surface) == 0 and len(ws.points) == 0


def test_progress_is_reported_up_to_the_total():
    calls = []
    constant_orientation_workspace(
        DEFAULT, resolution=8, progress=lambda d, t: calls.append((d, t))
    )
    assert calls[-1] == (8, 8) and all(d <= t for d, t in calls)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"resolution": 3}, "resolution"),
        ({"resolution": 8.5}, "resolution"),
        ({"orientation": (0.0, 0.0)}, "orientation"),
        ({"orientation": (0.0, math.nan, 0.0)}, "orientation"),
        ({"leg_radius": -1.0}, "leg_radius"),
        ({"leg_radius": 1e308}, "leg_radius must be at most"),
        ({"resolution": 2000}, "resolution must be an integer from 4 to 256"),
    ],
)
def test_bad_workspace_input_is_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        constant_orientation_workspace(DEFAULT, **kwargs)


# -- yaw and tilt -----------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(-10, 10), min_size=1, max_size=5),
    st.lists(st.floats(0.01, 5), min_size=5, max_size=5),
    st.lists(st.floats(0.0, 1.0, exclude_max=True), min_size=5, max_size=5),
    st.integers(0, 40),
)
# An edge on a section boundary, found by hypothesis: the end is one final width away.
@example(starts=[5.0], widths=[4.122256295262094] + [1.0] * 4, cuts=[0.75] + [0.0] * 4, steps=30)
def test_narrowing_closes_in_on_each_brackets_threshold_to_the_asked_precision(
    starts, widths, cuts, steps
):
    p_in = np.array(starts)
    width = np.array(widths[: p_in.size])
    edge = p_in + np.array(cuts[: p_in.size]) * width  # fails from here on
    end = orientation._narrow(lambda k, v: v < edge[k], p_in, p_in + width, steps)
    assert np.all((p_in <= end) & ((end < edge) | (end == p_in)))
    # Exact arithmetic ends within width 2^-steps; each computed value adds a few ulps
    # (an edge on a section boundary ends exactly one final width away).
    assert np.all(edge - end <= width * 2.0**-steps + 8 * np.spacing(np.abs(edge)))


def test_narrowing_keeps_the_first_failure_from_the_reachable_end():
    # Reachable below 0.3 and again in (0.4, 0.9), where a bisection would look first: the
    # end found is the first one.
    end = orientation._narrow(
        lambda k, v: (v < 0.3) | ((v > 0.4) & (v < 0.9)), np.array([0.0]), np.array([1.0]), 30
    )
    assert end[0] == pytest.approx(0.3, abs=1e-9) and end[0] < 0.3


def test_yaw_range_of_the_default_design_is_set_by_the_pistons():
    # Pure yaw psi at the reset height h: outer legs reach sqrt(h^2 + (2 rb sin(psi/2))^2).
    d = DEFAULT
    psi = 2 * math.asin(math.sqrt(d.piston_range[1] ** 2 - d.stroke**2) / (2 * d.outer_radius))
    yr = yaw_range(d)
    assert not yr.full
    assert yr.high == pytest.approx(psi, abs=1e-9) and yr.low == pytest.approx(-psi, abs=1e-9)
    assert yaw_range(d, stewart=True) == pytest.approx(yr)


def test_yaw_range_of_the_imidas_design_is_set_by_leg_interference():
    d = IMIDAS
    psi = 2 * math.acos(2 * default_leg_radius(d) / (d.outer_radius - d.inner_radius))
    yr = yaw_range(d)
    assert yr.high == pytest.approx(psi, abs=1e-9) and yr.low == pytest.approx(-psi, abs=1e-9)
    # With thin legs nothing stops a full turn.
    assert yaw_range(d, leg_radius=0.0).full
    just_out = check_limits(d, [0, 0, d.stroke, 0, 0, yr.high + 1e-6])
    assert not just_out.ok[0] and "Legs 1-2 collide" in just_out.violations


def test_yaw_range_is_nan_when_yaw_zero_is_out_of_reach():
    yr = yaw_range(DEFAULT, [0, 0, 5000.0])
    assert math.isnan(yr.low) and math.isnan(yr.high) and not yr.full


def test_tilt_poses_turn_the_normal_towards_the_azimuth():
    az, tilt = np.array([0.0, 1.0, 4.0]), np.array([0.2, 0.5, 0.9])
    R = rotation_matrix(tilt_poses([0, 0, 1], az, tilt))
    expected = np.stack([np.cos(az) * np.sin(tilt), np.sin(az) * np.sin(tilt), np.cos(tilt)], 1)
    np.testing.assert_allclose(R[:, :, 2], expected, atol=1e-14)
    np.testing.assert_allclose(
        np.einsum("nij,nik->njk", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-14
    )


@pytest.fixture(scope="module")
def tilts():
    return tilt_limits(DEFAULT, directions=72, samples=90)


def test_tilt_limits_are_sharp_and_follow_the_design_symmetry(tilts):
    azimuth, max_tilt = tilts
    assert np.all(np.isfinite(max_tilt)) and np.all(max_tilt > 0.3)
    inner = tilt_poses(DEFAULT.reset_pose[:3], azimuth, max_tilt - 1e-6)
    outer = tilt_poses(DEFAULT.reset_pose[:3], azimuth, max_tilt + 1e-6)
    assert np.all(check_limits(DEFAULT, inner).ok) and not np.any(check_limits(DEFAULT, outer).ok)
    # Three-fold symmetry (120 degrees = 24 steps) and the mirror x -> -x (azimuth a ->
    # pi - a, which swaps legs 3, 4 with 5, 6 and maps motor angles theta -> pi - theta).
    np.testing.assert_allclose(max_tilt, np.roll(max_tilt, 24), atol=1e-7)
    mirror = (36 - np.arange(72)) % 72
    np.testing.assert_allclose(max_tilt, max_tilt[mirror], atol=1e-7)


def test_orientation_workspace_matches_the_detailed_check():
    ow = orientation_workspace(DEFAULT, resolution=12, directions=12)
    grid = np.stack(np.meshgrid(ow.roll, ow.pitch, ow.yaw, indexing="ij"), -1).reshape(-1, 3)
    poses = np.concatenate([np.broadcast_to(ow.position, grid.shape), grid], axis=1)
    assert np.array_equal(check_limits(DEFAULT, poses).ok, ow.inside.reshape(-1))
    weights = np.broadcast_to(np.cos(ow.pitch)[None, :, None], ow.inside.shape)
    assert ow.fraction == pytest.approx(np.sum(weights * ow.inside) / np.sum(weights))
    assert 0 < ow.fraction < 1
    assert ow.yaw_range == yaw_range(DEFAULT)


def test_orientation_capability_falls_with_height():
    # Thesis chapter 6: "orientation capability decreases as the distance of the platform
    # from the base increases", checked over the upper part of the piston range.
    spans, tilts = [], []
    for z in (2000.0, 2400.0, 2800.0):
        yr = yaw_range(DEFAULT, [0, 0, z])
        spans.append(yr.high - yr.low)
        tilts.append(np.min(tilt_limits(DEFAULT, [0, 0, z], directions=12, samples=45)[1]))
    assert spans[0] > spans[1] > spans[2] and tilts[0] > tilts[1] > tilts[2]


# -- Stewart counterpart ----------------------------------------------------------------


def _moved(pose, twist):
    """Pose after a small twist (v, omega) in the base frame."""
    R = rotation_matrix(pose)
    w = twist[3:]
    angle = np.linalg.norm(w)
    K = np.cross(np.eye(3), w / angle) if angle else np.zeros((3, 3))
    dR = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    return np.concatenate([pose[:3] + twist[:3], euler_from_matrix(dR @ R)])


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_stewart_jacobian_matches_finite_differences(seed):
    pose = random_poses(IMIDAS, 1, seed=seed)[0]
    rng = np.random.default_rng(seed)
    twist = rng.normal(size=6) * [1, 1, 1, 1e-3, 1e-3, 1e-3]
    h = 1e-3
    plus = stewart_inverse_kinematics(IMIDAS, _moved(pose, h * twist))
    minus = stewart_inverse_kinematics(IMIDAS, _moved(pose, -h * twist))
    fd = (plus - minus) / (2 * h)
    np.testing.assert_allclose(
        stewart_inverse_jacobian(IMIDAS, pose) @ twist, fd, rtol=1e-6, atol=1e-7
    )
    # The congruent Stewart platform is badly conditioned: compare against its condition.
    J = stewart_inverse_jacobian(IMIDAS, pose)
    residual = np.linalg.norm(stewart_forward_jacobian(IMIDAS, pose) @ J - np.eye(6))
    assert residual < 1e-12 * np.linalg.cond(J)


def test_stewart_ik_is_the_leg_length_and_matches_the_hybrid_pistons():
    poses = random_poses(DEFAULT, 50, seed=4)
    lengths = stewart_inverse_kinematics(DEFAULT, poses)
    A = platform_anchors(DEFAULT.platform_points, poses)
    np.testing.assert_allclose(
        lengths, np.linalg.norm(A - DEFAULT.base_points, axis=-1), rtol=1e-14
    )
    np.testing.assert_allclose(
        lengths[:, [1, 3, 5]], inverse_kinematics(DEFAULT, poses)[:, 3:], rtol=1e-13
    )
    assert stewart_inverse_kinematics(DEFAULT, poses[0]).shape == (6,)


def test_stewart_on_the_congruent_anchors_is_singular_where_the_hybrid_is_not():
    # All six legs are parallel at orientation 0: the Stewart Jacobian has rank 3 there.
    pose = np.array([300.0, -200.0, 2100.0, 0, 0, 0])
    assert np.linalg.matrix_rank(stewart_inverse_jacobian(DEFAULT, pose)) == 3
    assert dexterity(DEFAULT, pose, stewart=True) < 1e-12
    assert dexterity(DEFAULT, pose) > 0.1
    # Pure yaw keeps it singular; the motors of the hybrid keep it well conditioned.
    yawed = pose + [0, 0, 0, 0, 0, 0.5]
    assert dexterity(DEFAULT, yawed, stewart=True) < 1e-12
    assert dexterity(DEFAULT, yawed) > 0.1
    poses = random_poses(DEFAULT, 200, seed=8)
    assert np.median(dexterity(DEFAULT, poses)) > 20 * np.median(
        dexterity(DEFAULT, poses, stewart=True)
    )


# -- accuracy ---------------------------------------------------------------------------


def _twist_errors(pose, perturbed):
    """Error twists (dx, dy, dz, rx, ry, rz) of poses against ``pose``."""
    R0 = rotation_matrix(pose)
    dR = rotation_matrix(perturbed) @ R0.T
    rot = 0.5 * np.stack(
        [dR[:, 2, 1] - dR[:, 1, 2], dR[:, 0, 2] - dR[:, 2, 0], dR[:, 1, 0] - dR[:, 0, 1]], 1
    )
    return np.concatenate([perturbed[:, :3] - pose[:3], rot], axis=1)


@pytest.mark.parametrize("seed", [0, 1])
def test_error_ellipsoid_matches_monte_carlo_through_the_forward_kinematics(seed):
    pose = random_poses(DEFAULT, 1, seed=seed)[0]
    ms, ps = 2e-5, 0.02
    q = inverse_kinematics(DEFAULT, pose)
    rng = np.random.default_rng(seed)
    n = 4000
    dq = rng.normal(size=(n, 6)) * np.array([ms] * 3 + [ps] * 3)
    fk = forward_kinematics(DEFAULT, q + dq, np.broadcast_to(pose, (n, 6)))
    assert np.all(fk.converged)
    err = _twist_errors(pose, fk.pose)
    cov_mc = err.T @ err / n
    e = error_ellipsoid(DEFAULT, pose, ms, ps)
    for block in (slice(0, 3), slice(3, 6)):
        a, b = e.covariance[block, block], cov_mc[block, block]
        assert np.linalg.norm(a - b) <= 0.1 * np.linalg.norm(a)
    # The axes and directions rebuild the covariance blocks.
    for axes, dirs, block in (
        (e.position_axes, e.position_directions, slice(0, 3)),
        (e.orientation_axes, e.orientation_directions, slice(3, 6)),
    ):
        np.testing.assert_allclose(
            dirs @ np.diag(axes**2) @ dirs.T, e.covariance[block, block], rtol=1e-9, atol=1e-20
        )
        assert np.all(np.diff(axes) <= 0)


def test_worst_case_error_is_the_worst_corner_through_the_forward_kinematics():
    pose = random_poses(DEFAULT, 1, seed=7)[0]
    ms, ps = 1e-6, 1e-3
    corners = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6, indexing="ij")).reshape(6, -1).T
    q = inverse_kinematics(DEFAULT, pose)
    dq = corners * np.array([ms] * 3 + [ps] * 3)
    fk = forward_kinematics(DEFAULT, q + dq, np.broadcast_to(pose, (64, 6)))
    err = _twist_errors(pose, fk.pose)
    e = error_ellipsoid(DEFAULT, pose, ms, ps)
    assert e.position_worst == pytest.approx(np.max(np.linalg.norm(err[:, :3], axis=1)), rel=1e-3)
    assert e.orientation_worst == pytest.approx(
        np.max(np.linalg.norm(err[:, 3:], axis=1)), rel=1e-3
    )
    # A box corner is never better than the 1-sigma ellipsoid's largest axis.
    assert e.position_worst >= e.position_axes[0]


def test_stewart_error_ellipsoid_uses_six_pistons():
    pose = np.array([100.0, 50.0, 2000.0, 0.1, -0.05, 0.4])
    e = error_ellipsoid(DEFAULT, pose, 123.0, 0.01, stewart=True)  # motor sigma unused
    J = stewart_forward_jacobian(DEFAULT, pose)
    np.testing.assert_allclose(e.covariance, 1e-4 * J @ J.T, rtol=1e-12)


def test_batched_error_ellipsoids_match_single_ones():
    poses = random_poses(DEFAULT, 5, seed=11)
    batch = error_ellipsoid(DEFAULT, poses)
    one = error_ellipsoid(DEFAULT, poses[3])
    np.testing.assert_allclose(batch.covariance[3], one.covariance)
    assert batch.position_worst.shape == (5,) and np.ndim(one.position_worst) == 0


def test_errors_grow_with_height():
    # Thesis chapter 6: "more sensitive to errors in actuators as the distance between
    # platform centroid and base frame increases".
    heights = [1200.0, 2000.0, 2800.0]
    worst = [error_ellipsoid(DEFAULT, [0, 0, z, 0, 0, 0]).position_worst for z in heights]
    assert worst[0] < worst[1] < worst[2]


@pytest.mark.parametrize("bad", [-1.0, math.nan, 1e308])
def test_bad_sigma_is_refused(bad):
    with pytest.raises(ValueError, match="motor_sigma"):
        error_ellipsoid(DEFAULT, DEFAULT.reset_pose, bad, 0.01)
    with pytest.raises(ValueError, match="piston_sigma"):
        error_ellipsoid(DEFAULT, DEFAULT.reset_pose, 0.01, bad)
    with pytest.raises(ValueError, match="piston_sigma"):
        design_study([1000], [1500], piston_sigma=bad, workers=1)


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"resolution": 2000}, "resolution must be an integer from 4 to 256"),
        ({"leg_radius": 1e308}, "leg_radius must be at most"),
        ({"inner_radii": range(101), "outer_radii": range(101)}, "at most 10,000 pairs"),
    ],
)
def test_a_design_study_refuses_absurd_sizes_before_it_starts(kwargs, needle):
    args = {"inner_radii": [1000], "outer_radii": [1500], **kwargs}
    with pytest.raises(ValueError, match=needle):
        design_study(args.pop("inner_radii"), args.pop("outer_radii"), **args)


# -- design study -----------------------------------------------------------------------


def test_design_study_in_parallel_equals_serial_and_skips_invalid_pairs(local_engine):
    kwargs = {"resolution": 8}
    calls = []
    serial = design_study(
        [1000, 1600],
        [1500, 2000],
        2000,
        workers=1,
        progress=lambda d, t: calls.append((d, t)),
        **kwargs,
    )
    parallel = design_study(
        [1000, 1600], [1500, 2000], 2000, scheduler=local_engine.address, **kwargs
    )
    assert [(r["inner_radius"], r["outer_radius"]) for r in serial] == [
        (1000, 1500),
        (1000, 2000),
        (1600, 2000),
    ]
    assert calls == [(1, 3), (2, 3), (3, 3)]
    assert serial == parallel
    assert all(list(r) == list(STUDY_COLUMNS) for r in serial)
    with pytest.raises(ValueError, match="outer_radius > inner_radius"):
        design_study([2000], [1000])


def test_design_study_shows_the_radius_trends_of_chapter_6():
    rows = design_study([800, 1200], [1500, 1900], 2000, resolution=8, workers=1)
    by = {(r["inner_radius"], r["outer_radius"]): r for r in rows}
    # Piston-driven (tilt) accuracy improves with the outer radius, motor-driven (yaw)
    # accuracy with the inner radius; the yaw range shrinks as the outer radius grows.
    for a in (800, 1200):
        assert (
            by[a, 1900]["piston_orientation_error_deg"]
            < by[a, 1500]["piston_orientation_error_deg"]
        )
        assert by[a, 1900]["yaw_span_deg"] < by[a, 1500]["yaw_span_deg"]
    for b in (1500, 1900):
        assert (
            by[1200, b]["motor_orientation_error_deg"] < by[800, b]["motor_orientation_error_deg"]
        )


# -- command line -----------------------------------------------------------------------


def test_cli_workspace_json(capsys):
    argv = ["workspace", "--inner-radius", "1000", "--outer-radius", "1500", "--stroke", "2000"]
    assert main(argv + ["--resolution", "16", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert abs(out["volume"] - SHELL_VOLUME) <= out["volume_error"]
    np.testing.assert_allclose(out["bounds"], SHELL_BOUNDS, atol=1.0)
    psi = math.degrees(yaw_range(DEFAULT).high)
    assert out["yaw_range_deg"] == pytest.approx([-psi, psi])
    assert main(argv + ["--resolution", "8", "--orientation", "10", "0", "30"]) == 0
    text = capsys.readouterr().out
    assert "volume:" in text and "bounds:" in text and "yaw range" in text


def test_cli_workspace_bad_input(capsys):
    argv = ["workspace", "--inner-radius", "1000", "--outer-radius", "1500"]
    assert main(argv + ["--resolution", "2"]) == 2
    assert "resolution" in capsys.readouterr().err
    assert main(["workspace", "--inner-radius", "1500", "--outer-radius", "1000"]) == 2


def test_cli_workspace_writes_its_surface_and_refuses_a_bad_mesh_file(tmp_path, capsys):
    argv = ["workspace", "--inner-radius", "1000", "--outer-radius", "1500", "--resolution", "16"]
    path = tmp_path / "ws.ply"
    assert main(argv + ["--mesh", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mesh"] == str(path)
    ws = constant_orientation_workspace(DEFAULT, resolution=16)
    vertices, faces = workspace_surface(ws)
    back = trimesh.load(path, process=False)
    np.testing.assert_allclose(back.vertices, vertices, rtol=1e-6)  # float32 in the file
    np.testing.assert_array_equal(back.faces, faces)
    # The surface runs within a cell of the boundary: its volume is the workspace's to within
    # that boundary layer.
    assert abs(back.volume - out["volume"]) <= back.area * float(np.max(ws.cell))
    for bad, why in ((tmp_path / "ws.step", "a mesh file ends in"), (tmp_path / "no/ws.stl", "no folder")):  # fmt: skip
        assert main(argv + ["--mesh", str(bad)]) == 2
        assert why in capsys.readouterr().err and not bad.exists()
    # Nothing reachable: no surface, exit code 1.
    empty = tmp_path / "empty.stl"
    assert main([*argv[:5], "--resolution", "8", "--orientation", "80", "0", "0", "--mesh", str(empty)]) == 1  # fmt: skip
    assert "nothing is reachable" in capsys.readouterr().out and not empty.exists()


def test_cli_design_study_writes_csv_and_plots(tmp_path, capsys):
    argv = [
        "design-study",
        "--inner-radii",
        "900",
        "1100",
        "--outer-radii",
        "1500",
        "--resolution",
        "8",
    ]
    assert main(argv + ["--workers", "1", "--out", str(tmp_path)]) == 0
    captured = capsys.readouterr()
    assert "2/2" in captured.err  # the progress bar
    with open(tmp_path / "design_study.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(r["inner_radius"]) for r in rows] == [900.0, 1100.0]
    assert list(rows[0]) == list(STUDY_COLUMNS)
    for name in ("workspace.png", "rotation.png", "accuracy.png"):
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000
