"""Path-tracking forward kinematics, the live slider step and the actuator sweeps: the tests of
:mod:`hybridpm.kinematics.tracking`, one algorithm in one module, so one file of about 600
lines."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from support import DEFAULT, IMIDAS, pose_box, random_poses, well_posed

from hybridpm import (
    Design,
    conditioning,
    constraint_jacobians,
    forward_kinematics,
    inverse_kinematics,
    leg_joints,
    reachability,
    singularity,
)
from hybridpm.kinematics import tracking
from hybridpm.kinematics.jacobian import SINGULARITY_TOL
from hybridpm.kinematics.sweep import THESIS_SWEEPS, sweep
from hybridpm.kinematics.tracking import live_step, track_forward_kinematics
from hybridpm.model.pose import pose_distance, rotation_angle, rotation_matrix, wrap_angle

L = DEFAULT.characteristic_length
#: The default geometry with limits wide enough to reach the singularities.
LOOSE = Design(
    1000.0,
    1500.0,
    2000.0,
    motor_range=(-math.pi, math.pi),
    piston_range=(1.0, 1e5),
    leg_length_range=(1.0, 1e5),
    ujoint_range=(0.0, math.pi),
    sphere_cone=math.pi,
)


def assert_same_poses(design, found, true, rel=1e-9):
    """Positions equal relative to max(|p|, characteristic length), angles to ``rel`` rad."""
    scale = np.maximum(np.linalg.norm(true[..., :3], axis=-1), design.characteristic_length)
    pos = np.linalg.norm(found[..., :3] - true[..., :3], axis=-1) / scale
    ang = np.abs(wrap_angle(found[..., 3:] - true[..., 3:]))
    assert np.all(pos <= rel), np.max(pos)
    assert np.all(ang <= rel), np.max(ang)


def assert_solves(design, poses, actuators, tol=1e-9):
    """The poses' inverse kinematics gives back the actuator values."""
    back = inverse_kinematics(design, poses)
    assert np.max(np.abs(wrap_angle(back[..., :3] - actuators[..., :3]))) <= tol
    assert np.max(np.abs(back[..., 3:] - actuators[..., 3:])) <= tol * design.characteristic_length


def smooth_pose_path(design, seed, samples, dense=200):
    """A smooth random pose path inside the test box, and whether it is well posed."""
    rng = np.random.default_rng(seed)
    lo, hi = pose_box(design)
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    centre = mid + rng.uniform(-0.5, 0.5, 6) * half
    amp = rng.uniform(-0.6, 0.6, (2, 6)) * half
    phase = rng.uniform(0, 2 * np.pi, (2, 6))

    def at(t):
        t = t[:, None]
        return (
            centre
            + amp[0] * np.sin(np.pi * t + phase[0])
            + amp[1] * np.sin(2 * np.pi * t + phase[1])
        )

    return at(np.linspace(0, 1, samples)), bool(
        well_posed(design, at(np.linspace(0, 1, dense))).all()
    )


# ---------------------------------------------------------------- smooth paths


@settings(max_examples=25, deadline=None)
@given(st.sampled_from([DEFAULT, IMIDAS]), st.integers(0, 2**32 - 1), st.integers(2, 16))
def test_tracking_follows_smooth_random_pose_paths(design, seed, samples):
    poses, ok = smooth_pose_path(design, seed, samples)
    assume(ok)
    path = inverse_kinematics(design, poses)
    res = track_forward_kinematics(design, path, poses[0])
    assert res.reached and res.event == "none" and res.event_index is None
    assert res.message == "" and res.ok.all()
    assert_same_poses(design, res.poses, poses)
    # The Newton FK at every sample, started from the previous sample's true pose.
    newton = forward_kinematics(design, path, np.vstack([poses[:1], poses[:-1]]))
    assert newton.converged.all()
    assert_same_poses(design, res.poses, newton.pose)
    np.testing.assert_allclose(res.conditioning, conditioning(design, poses)[0], rtol=1e-6)
    np.testing.assert_array_equal(res.last_pose, res.poses[-1])
    np.testing.assert_array_equal(res.last_actuators, path[-1])


def test_a_long_segment_is_subdivided_and_stays_on_its_assembly_mode():
    start = DEFAULT.reset_pose
    for end in random_poses(DEFAULT, 6, seed=11):
        line = start + np.linspace(0, 1, 100)[:, None] * (end - start)
        assert well_posed(DEFAULT, line).all()
        path = inverse_kinematics(DEFAULT, np.stack([start, end]))
        res = track_forward_kinematics(DEFAULT, path, start)
        assert res.reached
        assert res.steps > 1
        assert_same_poses(DEFAULT, res.poses[1], end)


def test_motor_angles_are_taken_the_short_way_round():
    poses, ok = smooth_pose_path(DEFAULT, 3, 10)
    assert ok
    path = inverse_kinematics(DEFAULT, poses)
    turned = path + np.array([2 * np.pi, 0.0, -2 * np.pi, 0.0, 0.0, 0.0])
    turned[::2, 1] -= 2 * np.pi
    res = track_forward_kinematics(DEFAULT, turned, poses[0])
    assert res.reached
    assert_same_poses(DEFAULT, res.poses, poses)


def test_a_start_pose_slightly_off_is_polished_onto_the_path():
    poses, ok = smooth_pose_path(DEFAULT, 5, 6)
    assert ok
    path = inverse_kinematics(DEFAULT, poses)
    off = poses[0] + np.r_[np.full(3, 1e-4), np.full(3, 1e-8)]
    assert not np.allclose(inverse_kinematics(DEFAULT, off), path[0], rtol=0, atol=1e-9)
    res = track_forward_kinematics(DEFAULT, path, off)
    assert res.reached
    assert_same_poses(DEFAULT, res.poses, poses)


# ---------------------------------------------------------------- singularities


def _pitched(pitch):
    pose = DEFAULT.reset_pose.copy()
    pose[4] = pitch
    return pose


def _first_kind_pose():
    """A pose of the default design where det J_x vanishes: the home pose pitched ~65 deg."""
    pitch = brentq(
        lambda a: np.linalg.det(constraint_jacobians(DEFAULT, _pitched(a))[0]),
        np.radians(60),
        np.radians(70),
        xtol=1e-15,
    )
    return _pitched(pitch)


def _ik_jacobian(design, pose, h=1e-6):
    """d(actuators)/d(pose) by central differences, lengths scaled by L (homogeneous)."""
    scale = np.r_[np.full(3, design.characteristic_length), np.ones(3)]
    cols = []
    for k in range(6):
        step = np.zeros(6)
        step[k] = h * scale[k]
        diff = inverse_kinematics(design, pose + step) - inverse_kinematics(design, pose - step)
        cols.append(diff / (2 * h))
    jac = np.array(cols).T
    jac[3:] /= design.characteristic_length
    return jac


def test_the_singular_pose_is_singular_by_finite_differences():
    # Independent of hybridpm.jacobian: the inverse kinematics loses rank there.
    sv = np.linalg.svd(_ik_jacobian(DEFAULT, _first_kind_pose()), compute_uv=False)
    home = np.linalg.svd(_ik_jacobian(DEFAULT, DEFAULT.reset_pose), compute_uv=False)
    assert sv[-1] / sv[0] < 1e-6 < home[-1] / home[0]


def _fold_path():
    """Actuators along a straight line through the image of the singular pose and beyond.

    The start pose is the singular pose moved along its null direction; the line meets
    the singular pose's actuators half-way between samples 9 and 10 (s = 1).
    """
    singular = _first_kind_pose()
    _, _, vt = np.linalg.svd(_ik_jacobian(DEFAULT, singular))
    null = vt[-1] * np.r_[np.full(3, L), np.ones(3)]
    start = singular + 0.05 * null / np.linalg.norm(vt[-1])
    q0, q1 = inverse_kinematics(DEFAULT, np.stack([start, singular]))
    s = np.linspace(0.0, 2.0, 20)[:, None]
    return q0 + s * (q1 - q0), start, singular


def test_a_path_beyond_a_fold_stops_at_the_first_kind_singularity():
    path, start, singular = _fold_path()
    res = track_forward_kinematics(DEFAULT, path, start, limits=False)
    assert res.event == "first kind"
    assert res.event_index == 10
    assert 9.45 < res.event_position < 9.5
    assert "singularity of the first kind" in res.message
    assert pose_distance(res.last_pose, singular, L) < 5e-3 * L
    assert res.ok[:10].all() and not res.ok[10:].any()
    assert np.isnan(res.poses[10:]).all() and np.isnan(res.conditioning[10:]).all()
    assert_solves(DEFAULT, res.poses[:10], path[:10])
    assert_solves(DEFAULT, res.last_pose, res.last_actuators)
    assert res.conditioning[9] < res.conditioning[0]


def test_without_margin_the_fold_still_stops_the_tracking_at_its_place():
    path, start, _ = _fold_path()
    res = track_forward_kinematics(DEFAULT, path, start, limits=False, margin=SINGULARITY_TOL)
    assert res.event in ("first kind", "no convergence")
    assert res.event_index == 10 and 9.49 < res.event_position < 9.5


def test_a_pose_path_through_a_singular_pose_is_stopped_there():
    singular = _first_kind_pose()
    pitches = singular[4] + np.linspace(-0.1, 0.1, 21)[:-1]
    poses = np.array([_pitched(a) for a in pitches])
    path = inverse_kinematics(DEFAULT, poses)
    res = track_forward_kinematics(DEFAULT, path, poses[0], limits=False)
    assert res.event == "first kind" and res.event_index == 10
    assert 9.9 < res.event_position < 10
    assert_same_poses(DEFAULT, res.poses[:10], poses[:10])


def _radial_axis_path():
    """Motor 1 held at 90 deg while its leg anchor drops through the leg's radial axis.

    Roll -60 deg puts the anchor A_1 at (0, 500, z - 866.03): its leg lies along the radial
    axis (the y axis) when z = 866.03, between samples 11 and 12.
    """
    roll = np.radians(-60.0)
    crossing = -1000.0 * np.sin(roll)
    poses = np.zeros((24, 6))
    poses[:, 2] = np.linspace(crossing + 400, crossing - 400, 24) + 7.0
    poses[:, 3] = roll
    path = inverse_kinematics(LOOSE, poses)
    path[:, 0] = np.pi / 2
    return path, poses


def _axis_distance(design, pose):
    """Distance of the motor-1 anchor from its radial axis, from the leg joint values."""
    _, a24, a35 = leg_joints(design, pose)[0]
    return a35 * np.sin(a24)


def test_a_motor_leg_reaching_its_radial_axis_is_a_second_kind_singularity():
    path, poses = _radial_axis_path()
    res = track_forward_kinematics(LOOSE, path, poses[0])
    assert res.event == "second kind" and res.event_index == 12
    assert 11 < res.event_position < 12
    # Stopped where the anchor comes within the margin of the axis, no farther.
    margin = 1e-3 * LOOSE.characteristic_length
    assert margin <= _axis_distance(LOOSE, res.last_pose) <= margin + 0.02
    assert_same_poses(LOOSE, res.poses[:12], poses[:12])


def test_a_motor_leg_crossing_its_radial_axis_is_caught_by_the_sign_of_j_q():
    path, poses = _radial_axis_path()
    res = track_forward_kinematics(LOOSE, path, poses[0], margin=SINGULARITY_TOL, locate_tol=1e-2)
    assert res.event == "second kind" and res.event_index == 12
    assert "crosses a singularity of the second kind" in res.message
    assert "Motor 1" in res.message
    assert 0 < _axis_distance(LOOSE, res.last_pose) < 0.02 * 35.0


def test_a_singular_start_pose_is_rejected():
    singular = _first_kind_pose()
    res = track_forward_kinematics(
        DEFAULT, inverse_kinematics(DEFAULT, singular)[None], singular, limits=False
    )
    assert res.event == "first kind" and res.event_index == 0
    assert res.message.startswith("At the start pose")
    assert not res.ok.any() and np.isnan(res.poses).all()


def test_the_step_checks_reject_a_far_correction_and_a_det_sign_change():
    # The safety nets of the step control, on one trial step each.
    from hybridpm.kinematics.tracking import _State, _Tracker

    tracker = _Tracker(DEFAULT, 1e-3, True, 1e-4)
    pose = random_poses(DEFAULT, 1, seed=21)[0]
    q = inverse_kinematics(DEFAULT, pose)
    state, failure = tracker._assess(pose, q, None)
    assert failure is None
    near = pose + np.r_[0.3, -0.2, 0.1, 1e-4, 2e-4, -1e-4]
    off = np.r_[np.full(3, 1e-3), np.full(3, 1e-7)]
    new, failure = tracker._trial(state, inverse_kinematics(DEFAULT, near), near + off)
    assert failure is None
    assert_same_poses(DEFAULT, new.pose, near)
    # Newton recovers from a 30 mm error, but that is more than the predicted motion.
    new, failure = tracker._trial(
        state, inverse_kinematics(DEFAULT, near), near + [30, 0, 0, 0, 0, 0]
    )
    assert new is None and failure.event == "no convergence" and not failure.bracket
    assert "jumps away" in failure.detail
    flipped = _State(state.pose, q, state.jx, state.jq, -state.det_sign)
    new, failure = tracker._trial(flipped, inverse_kinematics(DEFAULT, near), near)
    assert new is None and failure.event == "first kind" and failure.bracket
    assert "det J_x changes sign" in failure.detail


# ---------------------------------------------------------------- limits


def test_a_vertical_path_stops_where_the_pistons_reach_their_maximum():
    z = np.linspace(2000.0, 3550.0, 16)
    poses = np.tile(DEFAULT.reset_pose, (16, 1))
    poses[:, 2] = z
    path = inverse_kinematics(DEFAULT, poses)
    res = track_forward_kinematics(DEFAULT, path, poses[0])
    # Every leg of a level platform is as long as its height: the limit is z = 1.5 S.
    expected = (1.5 * DEFAULT.stroke - z[0]) / (z[1] - z[0])
    assert res.event == "limits" and res.event_index == 10
    assert expected - 1.1e-4 <= res.event_position <= expected
    assert 3000.0 - 0.02 <= res.last_pose[2] <= 3000.0
    assert "Piston 1" in res.message and "above the maximum" in res.message
    np.testing.assert_array_equal(res.ok, np.arange(16) < 10)
    assert np.isnan(res.poses[10:]).all()
    assert_same_poses(DEFAULT, res.poses[:10], poses[:10])

    free = track_forward_kinematics(DEFAULT, path, poses[0], limits=False)
    assert free.reached
    assert_same_poses(DEFAULT, free.poses, poses)


def test_a_limit_is_located_where_the_newton_solutions_leave_it():
    design = IMIDAS
    poses = np.tile(design.reset_pose, (9, 1))
    poses[:, 0] = np.linspace(0.0, 4000.0, 9)
    poses[:, 5] = np.linspace(0.0, 0.6, 9)
    path = inverse_kinematics(design, poses)
    res = track_forward_kinematics(design, path, poses[0])
    assert res.event == "limits"
    i = res.event_index - 1
    # Independent route: bisection on the reachability of Newton solutions on the chord.

    def reachable(s):
        q = path[i] + s * (path[i + 1] - path[i])
        fk = forward_kinematics(design, q, poses[i] + s * (poses[i + 1] - poses[i]))
        assert fk.converged
        return bool(reachability(design, fk.pose).ok[0])

    lo, hi = 0.0, 1.0
    assert reachable(lo) and not reachable(hi)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reachable(mid) else (lo, mid)
    assert abs(res.event_position - (i + lo)) <= 2e-4
    assert bool(reachability(design, res.last_pose).ok[0])


def test_a_start_pose_outside_the_limits_is_rejected():
    pose = DEFAULT.reset_pose.copy()
    pose[2] = 3100.0
    path = inverse_kinematics(DEFAULT, np.stack([pose, pose - [0, 0, 200, 0, 0, 0]]))
    res = track_forward_kinematics(DEFAULT, path, pose)
    assert res.event == "limits" and res.event_index == 0
    assert res.message.startswith("At the start pose") and "Piston 1" in res.message
    assert np.isnan(res.poses).all() and not res.ok.any()
    np.testing.assert_array_equal(res.last_pose, pose)
    assert track_forward_kinematics(DEFAULT, path, pose, limits=False).reached


# ---------------------------------------------------------------- live step


def test_live_steps_reach_slider_targets():
    rng = np.random.default_rng(4)
    for pose in random_poses(DEFAULT, 20, seed=9):
        current = inverse_kinematics(DEFAULT, pose)
        target = current.copy()
        k = rng.integers(6)
        target[k] += np.radians(rng.uniform(-2, 2)) if k < 3 else rng.uniform(-20, 20)
        step = live_step(DEFAULT, pose, target, actuators=current)
        assert step.ok and step.event == "none" and step.message == ""
        assert_solves(DEFAULT, step.pose, target)
        newton = forward_kinematics(DEFAULT, target, pose)
        assert newton.converged
        assert_same_poses(DEFAULT, step.pose, newton.pose)
        np.testing.assert_array_equal(step.actuators, target)
        np.testing.assert_array_equal(step.reached_pose, step.pose)
        assert step.conditioning == pytest.approx(float(conditioning(DEFAULT, step.pose)[0]))
        again = live_step(DEFAULT, pose, target)  # current actuators from the pose
        np.testing.assert_allclose(again.pose, step.pose, atol=1e-9)


def test_a_live_step_from_what_the_step_before_knows_is_the_same_without_its_start_work(
    monkeypatch,
):
    # The start's work: its Jacobians, limits, singularity checks and (checking the start
    # against its actuators) inverse kinematics.
    counted = dict.fromkeys(
        ("constraint_jacobians", "reachability", "singularity_codes", "inverse_kinematics"), 0
    )
    for name in counted:
        original = getattr(tracking, name)

        def count(*args, _name=name, _original=original):
            counted[_name] += 1
            return _original(*args)

        monkeypatch.setattr(tracking, name, count)
    rng = np.random.default_rng(8)
    pose = DEFAULT.reset_pose.copy()
    step = live_step(DEFAULT, pose, inverse_kinematics(DEFAULT, pose))
    for _ in range(12):
        target = step.actuators.copy()
        k = rng.integers(6)
        target[k] += np.radians(rng.uniform(-1, 1)) if k < 3 else rng.uniform(-10, 10)
        before = dict(counted)
        fresh = live_step(DEFAULT, step.pose, target, actuators=step.actuators)
        used = {name: counted[name] - before[name] for name in counted}
        before = dict(counted)
        chained = live_step(DEFAULT, step.pose, target, actuators=step.actuators, known=step.known)
        # The start's come from the step before; the rest is the same.
        assert {name: counted[name] - before[name] for name in counted} == {
            name: n - 1 for name, n in used.items()
        }
        assert fresh.ok and chained.ok
        np.testing.assert_array_equal(chained.pose, fresh.pose)
        assert chained.conditioning == fresh.conditioning
        known = chained.known
        np.testing.assert_array_equal(known.pose, chained.pose)
        np.testing.assert_array_equal(known.actuators, target)
        jx, jq = constraint_jacobians(DEFAULT, chained.pose, target)
        np.testing.assert_array_equal(known.jx, jx)
        np.testing.assert_array_equal(known.jq, jq)
        assert known.reach.ok[0] and bool(reachability(DEFAULT, chained.pose).ok[0])
        assert known.det_sign == np.sign(np.linalg.det(jx))
        assert known.margin == tracking.SINGULARITY_MARGIN
        assert singularity(DEFAULT, chained.pose, known.margin) == "none"
        assert known.inverse_condition == chained.conditioning
        assert chained.conditioning == pytest.approx(conditioning(DEFAULT, chained.pose)[0], 1e-12)
        step = chained
    with pytest.raises(ValueError, match="known must be of the start pose"):
        live_step(DEFAULT, DEFAULT.reset_pose, step.actuators, known=step.known)


def test_a_live_step_beyond_the_limits_leaves_the_platform_where_it_was():
    pose = DEFAULT.reset_pose.copy()
    pose[2] = 2990.0
    current = inverse_kinematics(DEFAULT, pose)
    target = current + np.array([0, 0, 0, 20.0, 20.0, 20.0])
    step = live_step(DEFAULT, pose, target)
    assert not step.ok and step.event == "limits"
    assert "Piston 1" in step.message
    np.testing.assert_array_equal(step.pose, pose)
    np.testing.assert_allclose(step.actuators, current, atol=1e-12)
    assert 2990.0 < step.reached_pose[2] <= 3000.0
    assert_solves(DEFAULT, step.reached_pose, step.reached_actuators)
    assert bool(reachability(DEFAULT, step.reached_pose).ok[0])


# ---------------------------------------------------------------- sweeps

THESIS_RANGES = {
    "Motor 1": np.radians([60.0, 120.0]),
    "Motors 1 and 2": np.radians([60.0, 120.0]),
    "Piston 1": [1200.0, 2800.0],
    "Pistons 1 and 2": [1200.0, 2800.0],
    "All actuators": [(np.radians(70.0), np.radians(110.0))] * 3 + [(1700.0, 2300.0)] * 3,
}


@pytest.mark.parametrize("name", list(THESIS_SWEEPS))
def test_the_thesis_sweeps_agree_by_tracking_and_by_newton(name):
    start = DEFAULT.reset_pose
    chosen = THESIS_SWEEPS[name]
    res = sweep(DEFAULT, start, chosen, THESIS_RANGES[name], steps=31)
    assert res.event == "none" and res.message == "" and res.event_index is None
    assert (res.newton_status == "converged").all()
    assert res.max_position_error <= 1e-9 * L
    assert res.max_orientation_error <= 1e-9
    assert_same_poses(DEFAULT, res.tracked, res.newton)
    assert_solves(DEFAULT, res.tracked, res.actuator_path)
    bounds = np.broadcast_to(np.asarray(THESIS_RANGES[name], dtype=float), (len(chosen), 2))
    np.testing.assert_allclose(res.inputs, np.linspace(bounds[:, 0], bounds[:, 1], 31))
    held = [k for k in range(6) if k not in chosen]
    home = inverse_kinematics(DEFAULT, start)
    np.testing.assert_allclose(
        res.actuator_path[:, held], np.broadcast_to(home[held], (31, len(held)))
    )
    # The middle sample has the start's actuator values: both routes give the start pose.
    assert_same_poses(DEFAULT, res.tracked[15], start)
    assert res.conditioning.shape == (31,) and np.all(res.conditioning > 0)


def test_a_sweep_into_the_limits_stops_there_and_newton_sees_the_same_limit():
    res = sweep(DEFAULT, DEFAULT.reset_pose, ["Motor 1"], np.radians([60.0, 165.0]), steps=31)
    assert res.event == "limits"
    k = res.event_index
    assert 0 < k < 31
    assert np.isnan(res.tracked[k:]).all() and np.isfinite(res.tracked[:k]).all()
    assert np.isnan(res.position_error[k:]).all()
    assert res.max_position_error <= 1e-9 * L
    assert "Motor 1 =" in res.message and "the sweep leaves the limits" in res.message
    ok = reachability(DEFAULT, res.newton[k - 1 : k + 1]).ok
    assert ok[0] and not ok[1]


def test_a_sweep_named_by_actuator_names_equals_one_by_indices():
    by_name = sweep(DEFAULT, DEFAULT.reset_pose, ["Piston 1", "Piston 2"], [1500.0, 2500.0], 7)
    by_index = sweep(DEFAULT, DEFAULT.reset_pose, (3, 4), [1500.0, 2500.0], 7)
    assert by_name.actuators == by_index.actuators == (3, 4)
    np.testing.assert_array_equal(by_name.tracked, by_index.tracked)


def test_a_sweep_starting_away_from_its_first_sample_gets_there_first():
    res = sweep(DEFAULT, DEFAULT.reset_pose, [5], [2500.0, 2400.0], 3)
    assert res.event == "none"
    assert_solves(DEFAULT, res.tracked, res.actuator_path)
    assert res.max_position_error <= 1e-9 * L


# ---------------------------------------------------------------- pose gaps


def test_rotation_angle_resolves_tiny_angles():
    a = random_poses(DEFAULT, 50, seed=1)
    tiny = a.copy()
    tiny[:, 5] += 1e-10
    # A pure yaw increment, whatever the pose, is a rotation by the same angle.
    np.testing.assert_allclose(rotation_angle(a, tiny), 1e-10, rtol=1e-5)
    b = random_poses(DEFAULT, 50, seed=2)
    R = np.einsum("nji,njk->nik", rotation_matrix(a), rotation_matrix(b))
    trace_angle = np.arccos(np.clip((np.trace(R, axis1=1, axis2=2) - 1) / 2, -1, 1))
    np.testing.assert_allclose(rotation_angle(a, b), trace_angle, atol=1e-7)


# ---------------------------------------------------------------- bad inputs

_POSES, _ = smooth_pose_path(DEFAULT, 3, 4)
_PATH = inverse_kinematics(DEFAULT, _POSES)


@pytest.mark.parametrize(
    "path, start, kwargs, message",
    [
        (_PATH[0], _POSES[0], {}, "actuator_path must have shape"),
        (_PATH[:, :5], _POSES[0], {}, "actuator_path must have shape"),
        (np.empty((0, 6)), _POSES[0], {}, "actuator_path must have shape"),
        (np.where(np.arange(6) == 4, np.nan, _PATH), _POSES[0], {}, "finite"),
        (_PATH * [1, 1, 1, 1, -1, 1], _POSES[0], {}, "piston lengths must be positive"),
        (_PATH, _POSES[:2], {}, "start_pose must have shape"),
        (_PATH, [np.nan] * 6, {}, "start_pose must be finite"),
        (_PATH, _POSES[1], {}, "start_pose does not match actuator_path"),
        (_PATH, _POSES[0], {"margin": 0.0}, "margin must lie in"),
        (_PATH, _POSES[0], {"margin": 1.0}, "margin must lie in"),
        (_PATH, _POSES[0], {"margin": "big"}, "margin must be a number"),
        (_PATH, _POSES[0], {"locate_tol": 0.0}, "locate_tol must lie in"),
        (_PATH, _POSES[0], {"locate_tol": 0.7}, "locate_tol must lie in"),
    ],
)
def test_bad_tracking_inputs_raise_clear_errors(path, start, kwargs, message):
    with pytest.raises(ValueError, match=message):
        track_forward_kinematics(DEFAULT, path, start, **kwargs)


def test_bad_live_step_inputs_raise_clear_errors():
    with pytest.raises(ValueError, match="target"):
        live_step(DEFAULT, _POSES[0], _PATH[1, :5])
    with pytest.raises(ValueError, match="pose"):
        live_step(DEFAULT, _POSES[:2], _PATH[1])
    with pytest.raises(ValueError, match="start_pose does not match"):
        live_step(DEFAULT, _POSES[0], _PATH[1], actuators=_PATH[2])


@pytest.mark.parametrize(
    "start, actuators, ranges, steps, message",
    [
        (DEFAULT.reset_pose, [], [1.0, 2.0], 5, "at least one actuator"),
        (DEFAULT.reset_pose, [6], [1.0, 2.0], 5, "integer 0..5"),
        (DEFAULT.reset_pose, [True], [1.0, 2.0], 5, "integer 0..5"),
        (DEFAULT.reset_pose, ["Motor 9"], [1.0, 2.0], 5, "unknown actuator"),
        (DEFAULT.reset_pose, [0, "Motor 1"], [1.0, 2.0], 5, "repeated"),
        (DEFAULT.reset_pose, [0], [1.0, 2.0, 3.0], 5, "ranges must have shape"),
        (DEFAULT.reset_pose, [0, 1], [[1.0, 2.0]] * 3, 5, "ranges must have shape"),
        (DEFAULT.reset_pose, [0], [1.0, np.inf], 5, "ranges must be finite"),
        (DEFAULT.reset_pose, [0], ["a", "b"], 5, "ranges must be numbers"),
        (DEFAULT.reset_pose, [0], [1.0, 2.0], 1, "steps must be an integer of at least 2"),
        (DEFAULT.reset_pose, [0], [1.0, 2.0], 2.5, "steps must be an integer"),
        ([0.0, 0.0, np.nan, 0.0, 0.0, 0.0], [0], [1.0, 2.0], 5, "start_pose must be finite"),
        (np.zeros((2, 6)), [0], [1.0, 2.0], 5, "start_pose must have shape"),
    ],
)
def test_bad_sweep_inputs_raise_clear_errors(start, actuators, ranges, steps, message):
    with pytest.raises(ValueError, match=message):
        sweep(DEFAULT, start, actuators, ranges, steps)


def test_a_refused_live_step_says_why_without_and_with_the_place():
    pose = DEFAULT.reset_pose
    target = inverse_kinematics(DEFAULT, pose)
    target[3] = 3400.0  # beyond the piston maximum of 3000
    step = live_step(DEFAULT, pose, target)
    assert not step.ok
    assert step.reason.startswith("leaves the limits") and "Piston 1" in step.reason
    assert step.message.endswith(" the path " + step.reason)
    ok = live_step(DEFAULT, pose, inverse_kinematics(DEFAULT, pose + [5, 0, 0, 0, 0, 0]))
    assert ok.ok and ok.reason == "" and ok.message == ""
