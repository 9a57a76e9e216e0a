"""The session state without any GUI: one PoseState per change, computed once and equal to
the core's answers; validation that keeps the last good state; recording, demonstration
and replay."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from browser import wait_for
from support import DEFAULT, random_poses

from app.state import pose as pose_module
from app.state.motions import DEMO_RATE
from app.state.pose import NEAR, PoseState, pose_ranges
from app.state.session import SessionState
from hybridpm import Design, conditioning, inverse_kinematics, reachability, singularity
from hybridpm.io.ikd import format_ikd, parse_ikd, sample_rows
from hybridpm.kinematics.motion import safe_poses
from hybridpm.kinematics.tracking import live_step
from hybridpm.model.units import pose_to_display


def record_changes(
    state, kinds=("design", "pose", "settled", "log", "notice", "recording", "demo", "replay")
):
    seen = []
    for kind in kinds:
        state.subscribe(kind, lambda c, kind=kind: seen.append((kind, c.source, c.detail)))
    return seen


def test_thousands_of_pose_changes_each_give_the_cores_answers(state):
    rng = np.random.default_rng(5)
    s = DEFAULT.stroke
    # Reachable, out of limits and near-singular poses alike.
    poses = np.concatenate(
        [
            random_poses(DEFAULT, 1000, seed=3),
            rng.uniform([-s, -s, 0.0, -1, -1, -3], [s, s, 2 * s, 1, 1, 3], (1500, 6)),
        ]
    )
    seen = record_changes(state, ("pose",))
    states = []
    for p in poses:
        state.set_pose(p)
        states.append(state.pose_state)
    assert len(seen) == len(poses)
    q = inverse_kinematics(DEFAULT, poses)
    ok = reachability(DEFAULT, poses).ok
    inv_cond = conditioning(DEFAULT, poses)[0]
    kinds = singularity(DEFAULT, poses)
    for i, ps in enumerate(states):
        np.testing.assert_array_equal(ps.pose, poses[i])
        np.testing.assert_allclose(ps.actuators, q[i], rtol=0, atol=1e-9 * s)
        assert ps.reachable == ok[i]
        assert ps.kind == kinds[i]
        assert ps.inverse_condition == pytest.approx(inv_cond[i], rel=1e-9, abs=1e-12)
        assert bool(ps.near) == (kinds[i] != "none" or inv_cond[i] < NEAR)
        assert (ps.warning() == "") == (not ps.near)
        assert not ps.pose.flags.writeable and not ps.actuators.flags.writeable
    assert 0.2 < ok.mean() < 0.95


def test_an_actuator_move_hands_its_actuators_in_instead_of_recomputing(state, monkeypatch):
    calls = []
    original = pose_module.inverse_kinematics
    monkeypatch.setattr(
        pose_module, "inverse_kinematics", lambda *a: calls.append(a) or original(*a)
    )
    pose = DEFAULT.reset_pose + [10.0, 0, 0, 0, 0, 0]
    given = inverse_kinematics(DEFAULT, pose)
    state.set_pose(pose, actuators=given, source="actuators")
    assert calls == [] and np.array_equal(state.actuators, given)
    state.set_pose(pose)
    assert len(calls) == 1


def test_an_actuator_step_hands_its_jacobians_and_limits_in(state, monkeypatch):
    calls = []
    spared = ("constraint_jacobians", "conditioning_from", "singularity_codes", "reachability")
    for name in ("inverse_kinematics", *spared):
        original = getattr(pose_module, name)
        monkeypatch.setattr(
            pose_module, name, lambda *a, _f=original, _n=name: calls.append(_n) or _f(*a)
        )
    start = state.pose_state
    target = start.actuators + [0, 0, 0, 10.0, 0, 0]
    step = live_step(DEFAULT, start.pose, target, actuators=start.actuators, known=start.known)
    state.set_pose(step.pose, known=step.known, source="actuators")
    assert calls == []
    ps, fresh = state.pose_state, PoseState.of(DEFAULT, step.pose, target)
    assert calls == list(spared)  # what the step spared
    np.testing.assert_array_equal(ps.actuators, target)
    np.testing.assert_allclose(ps.jx, fresh.jx, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ps.jq, fresh.jq, rtol=1e-12)
    assert ps.inverse_condition == pytest.approx(fresh.inverse_condition, rel=1e-12)
    assert (ps.kind, ps.near, ps.reachable) == (fresh.kind, fresh.near, fresh.reachable)
    assert ps.known.reach is step.known.reach


def test_a_chain_of_actuator_steps_gives_the_pose_states_of_their_poses(state):
    # Each step hands its checks on to the next: what they spare must not change an answer.
    rng = np.random.default_rng(11)
    steps = 0
    for _ in range(150):
        start = state.pose_state
        target = start.actuators.copy()
        k = int(rng.integers(0, 6))
        target[k] += math.radians(2.0) * rng.uniform(-1, 1) if k < 3 else rng.uniform(-20, 20)
        step = live_step(DEFAULT, start.pose, target, actuators=start.actuators, known=start.known)
        if not step.ok:
            continue
        steps += 1
        state.set_pose(step.pose, known=step.known, source="actuators")
        ps, fresh = state.pose_state, PoseState.of(DEFAULT, step.pose, target)
        assert ps.inverse_condition == fresh.inverse_condition
        assert (ps.kind, ps.near, ps.reachable) == (fresh.kind, fresh.near, fresh.reachable)
        assert ps.known.det_sign == np.sign(np.linalg.det(fresh.jx))
    assert steps > 100


def test_the_forward_jacobian_is_computed_once_and_maps_actuator_rates_to_twists(state):
    state.set_pose(DEFAULT.reset_pose + [100.0, -50.0, 30.0, 0.05, -0.02, 0.1])
    ps = state.pose_state
    J = ps.forward_jacobian
    assert ps.forward_jacobian is J  # cached
    np.testing.assert_allclose(J @ (ps.jx / ps.jq[:, None]), np.eye(6), atol=1e-9)
    state.set_pose([0.0, 400.0, 500.0, math.radians(-30.0), 0.0, 0.0])  # second kind
    assert state.pose_state.kind == "second kind" and state.pose_state.forward_jacobian is None


def test_a_users_pose_must_be_finite_and_within_the_slider_ranges(state):
    state.set_pose(DEFAULT.reset_pose + [1.0, 0, 0, 0, 0, 0])
    before = state.pose_state
    ranges = pose_ranges(DEFAULT)
    for bad, message in [
        ([np.nan, 0, 2000, 0, 0, 0], "finite"),
        ([0, 0, 2000, np.inf, 0, 0], "finite"),
        ([2000.5, 0, 2000, 0, 0, 0], "x must lie within -2000 .. 2000"),
        ([0, 0, 4000.1, 0, 0, 0], "z must lie within 0 .. 4000"),
        ([0, 0, 2000, 0, 0, 3.2], "yaw must lie within -180 .. 180"),
    ]:
        with pytest.raises(ValueError, match=message):
            state.set_pose(bad)
        assert state.pose_state is before
    # Other movers may go anywhere finite (an actuator move, a replayed file).
    state.set_pose([0, 0, 4500.0, 0, 0, 0], source="replay")
    assert state.pose[2] == 4500.0 and ranges[2, 1] == 4000.0


def test_a_construction_change_is_validated_announced_and_clips_the_pose(state):
    seen = record_changes(state, ("design", "pose"))
    state.set_pose([1500.0, -1800.0, 3500.0, 0, 0, 0])
    seen.clear()
    with pytest.raises(ValueError, match=r"outer_radius \(900\) must be greater than inner_radius"):
        state.change_construction("outer_radius", 900.0)
    assert state.design == DEFAULT and seen == []
    state.change_construction("stroke", 1000.0)
    assert state.design.stroke == 1000.0
    assert [k for k, *_ in seen] == ["design", "pose"] and seen[1][1] == "design"
    np.testing.assert_array_equal(state.pose[:3], [1000.0, -1000.0, 2000.0])
    assert state.log[-1].endswith("Max stroke changed to: 1000 mm")
    np.testing.assert_allclose(state.actuators, inverse_kinematics(state.design, state.pose))
    with pytest.raises(ValueError, match="finite"):
        state.change_construction("inner_radius", float("nan"))


def test_every_notification_of_one_change_goes_out_in_one_batch(scheduler):
    batches = []

    class Batch:
        def __enter__(self):
            batches.append("enter")

        def __exit__(self, *exc):
            batches.append("exit")

    state = SessionState(DEFAULT, scheduler, batch=Batch)
    try:
        state.subscribe("pose", lambda c: batches.append("pose"))
        state.subscribe("recording", lambda c: batches.append("recording"))
        state.start_sampling()
        batches.clear()
        state.set_pose(DEFAULT.reset_pose + [5.0, 0, 0, 0, 0, 0])
        # Nested batches are fine in viser; what matters is that the outer one holds all.
        assert batches[0] == "enter" and batches[-1] == "exit"
        assert {"pose", "recording"} <= set(batches)
    finally:
        state.close()


def test_settled_changes_are_coalesced_and_end_on_the_latest_pose(state):
    settled = []
    state.subscribe("settled", lambda c: settled.append(state.pose.copy()))
    for x in np.linspace(0.0, 200.0, 300):
        state.set_pose(DEFAULT.reset_pose + [x, 0, 0, 0, 0, 0])
        time.sleep(0.001)
    wait_for(lambda: settled and settled[-1][0] == 200.0, what="the last settled pose")
    assert len(settled) < 100
    state.set_pose(DEFAULT.reset_pose)
    state.settle()  # now, in this thread
    assert settled[-1][0] == 0.0


def test_readouts_follow_every_users_change_and_a_motion_ten_times_a_second(state):
    shown = []
    state.subscribe("readout", lambda c: shown.append((c.source, state.pose.copy())))
    for x in (10.0, 20.0):  # a user's changes: each at once, in the change's own batch
        state.set_pose(DEFAULT.reset_pose + [x, 0, 0, 0, 0, 0])
        assert shown[-1][0] == "user" and shown[-1][1][0] == x
    shown.clear()
    start = time.monotonic()
    assert state.start_demo()
    wait_for(lambda: state.demo_player.frames >= 45, what="1.5 s of demonstration frames")
    state.stop_demo("test")
    elapsed, frames = time.monotonic() - start, state.demo_player.frames
    wait_for(lambda: np.array_equal(shown[-1][1], state.pose), what="the last frame shown")
    assert {source for source, _ in shown} == {"motion"}
    # Every 0.1 s at most (by the clock, however many frames a busy host managed), with the
    # first and the last frame's own; and not much less often than every third frame.
    assert frames / 6 <= len(shown) <= elapsed / 0.1 + 2
    state.set_pose(DEFAULT.reset_pose + [0, 30.0, 0, 0, 0, 0], source="replay")
    state.settle()  # shown now, in this thread
    assert shown[-1][1][1] == 30.0


def test_the_recording_holds_every_applied_pose_in_core_units(state):
    clock = {"t": 10.0}
    state._clock = lambda: clock["t"]
    state.start_sampling()
    poses = [DEFAULT.reset_pose + [x, 0.5 * x, 0, 0.01, 0, -0.02] for x in (100.0, 200.0, 300.0)]
    for p in poses:
        clock["t"] += 0.25
        state.set_pose(p)
    state.stop_sampling()
    state.set_pose(DEFAULT.reset_pose)  # not recorded
    assert len(state.recording) == 3
    np.testing.assert_allclose(state.recording.poses, poses)
    np.testing.assert_allclose(state.recording.times, [0.0, 0.25, 0.5])
    # Sampling again continues the times after the last sample.
    state.start_sampling()
    clock["t"] += 100.0
    state.set_pose(poses[0])
    assert state.recording.times[-1] == pytest.approx(0.5 + 1.0 / DEMO_RATE)
    state.stop_sampling()
    rows = state.recording.rows()
    np.testing.assert_allclose(rows[:, 1:7], pose_to_display(state.recording.poses))
    data = parse_ikd(state.ikd_bytes().decode())
    np.testing.assert_array_equal(data.samples, rows)
    np.testing.assert_allclose(data.actuators, inverse_kinematics(DEFAULT, data.poses), atol=1e-9)
    state.clear_recording()
    assert len(state.recording) == 0 and state.log[-1].endswith("(4 samples removed)")


def test_a_full_recording_stops_sampling_and_drops_nothing(state):
    from hybridpm.io.recording import Recording

    state.recording = Recording(capacity=3)
    seen = record_changes(state, ("notice",))
    state.start_sampling()
    for x in range(5):
        state.set_pose(DEFAULT.reset_pose + [float(x), 0, 0, 0, 0, 0])
    assert len(state.recording) == 3 and not state.sampling
    assert seen and seen[0][2][0] == "Recording full" and "nothing was dropped" in seen[0][2][1]
    np.testing.assert_allclose(state.recording.poses[:, 0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="save and clear the data first"):
        state.start_sampling()


def test_file_names_are_checked_and_get_their_extension(state):
    assert state.set_file_name("  run one ") == "run one.ikd"
    assert state.set_file_name("b.IKD") == "b.IKD"
    for bad in ("", "   ", "a/b", "c:d", "..", 'x"y'):
        with pytest.raises(ValueError, match="cannot name a file; keeping 'b.IKD'"):
            state.set_file_name(bad)
    assert state.file_name == "b.IKD"


def test_the_demonstration_moves_through_safe_poses_and_a_users_change_stops_it(state):
    shown = []
    state.subscribe("pose", lambda c: c.source == "demo" and shown.append(state.pose.copy()))
    assert state.start_demo()
    wait_for(lambda: len(shown) > 30, timeout=10, what="demonstration frames")
    state.set_pose(DEFAULT.reset_pose + [1.0, 0, 0, 0, 0, 0])
    assert not state.demo_running
    assert state.log[-1].endswith("Stop demonstration (pose changed by hand)")
    n = len(shown)
    time.sleep(0.2)
    assert len(shown) == n
    assert safe_poses(DEFAULT, np.array(shown)).all()
    # Consecutive frames are close: a smooth motion, not jumps.
    steps = np.linalg.norm(np.diff(np.array(shown)[:, :3], axis=0), axis=1)
    assert steps.max() < 0.2 * DEFAULT.outer_radius


def test_the_demonstration_walks_back_after_a_construction_change_or_stops_saying_why(state):
    state.set_pose(DEFAULT.reset_pose + [0, 0, 700.0, 0, 0, 0])  # z = 2700: pistons in range
    assert state.start_demo()
    # A shorter stroke leaves the platform far out of its limits (issue 11, defect 5).
    state.change_construction("stroke", 1000.0)
    assert state.demo_running and not state.pose_state.reachable
    assert any("walking back into the workspace" in line for line in state.log)
    wait_for(lambda: state.pose_state.reachable, timeout=10, what="the walk back")
    wait_for(
        lambda: safe_poses(state.design, state.pose[None])[0] and state.demo_running,
        what="the demonstration going on inside",
    )
    state.stop_demo("test")
    # A construction whose reset pose is out of its limits too: refused, with the reason.
    narrow = state.design.with_changes(motor_range=(math.radians(100), math.radians(110)))
    state.set_design(narrow)
    assert not state.start_demo() and not state.demo_running
    assert "Demonstration not started" in state.log[-1] and "reset pose" in state.log[-1]


def _file(design: Design, poses: np.ndarray, dt: float = 0.1, actuators=None) -> bytes:
    times = np.arange(len(poses)) * dt
    q = inverse_kinematics(design, poses) if actuators is None else actuators
    return format_ikd(design, sample_rows(times, poses, q)).encode()


def test_a_replay_applies_its_construction_plays_to_the_end_and_seeks(state):
    other = Design(1200.0, 1600.0, 1800.0)
    poses = np.array([other.reset_pose + [10.0 * i, 0, 5.0 * i, 0, 0, 0.01 * i] for i in range(5)])
    data = parse_ikd(_file(other, poses).decode())
    notes = state.open_replay("other.ikd", data)
    assert state.design == other and "construction was applied" in notes[0]
    np.testing.assert_allclose(state.pose, poses[0], atol=1e-12)
    shown = []
    state.subscribe("pose", lambda c: c.source == "replay" and shown.append(state.replay_index))
    state.play()
    wait_for(
        lambda: any("Replay of other.ikd finished" in line for line in state.log), what="the end"
    )
    assert not state.replay_playing and shown == sorted(shown) and shown[-1] == 4
    np.testing.assert_allclose(state.pose, poses[-1], atol=1e-12)
    state.seek(0.25)
    np.testing.assert_allclose(state.pose, poses[2], atol=1e-12)
    # Actuator columns that disagree with the poses are noted; the poses are replayed.
    wrong = inverse_kinematics(other, poses)
    wrong[:, 3] += 1.0
    notes = state.open_replay("odd.ikd", parse_ikd(_file(other, poses, actuators=wrong).decode()))
    assert any("differ from the inverse kinematics" in n for n in notes)


def test_playing_stops_the_demonstration_and_a_pose_change_pauses_it(state):
    poses = np.array([DEFAULT.reset_pose + [2.0 * i, 0, 0, 0, 0, 0] for i in range(300)])
    state.open_replay("long.ikd", parse_ikd(_file(DEFAULT, poses, dt=1 / 30).decode()))
    state.start_demo()
    state.play()
    assert state.replay_playing and not state.demo_running
    wait_for(lambda: state.replay_index > 3, what="playback to advance")
    state.set_pose(DEFAULT.reset_pose + [0, 100.0, 0, 0, 0, 0])
    assert not state.replay_playing
    assert state.log[-1].endswith("Replay paused (the pose was changed)")
    stopped = state.replay_index
    time.sleep(0.2)
    assert state.replay_index == stopped and state.pose[1] == 100.0


def test_the_load_is_validated_and_its_mass_properties_follow_the_design(state):
    mp = state.massprops
    assert mp.moving.mass == 100.0 and state.massprops is mp
    with pytest.raises(ValueError, match="mass must be finite and >= 0"):
        state.set_load("platform_mass", -5.0)
    assert state.load.platform_mass == 100.0
    state.set_load("payload_mass", 20.0)
    assert state.massprops.moving.mass == 120.0
    state.change_construction("outer_radius", 1800.0)
    assert state.massprops is not mp and state.massprops.moving.mass == 120.0


def test_a_closed_state_runs_no_more_frames(state):
    state.start_demo()
    wait_for(lambda: state.demo_player.frames > 2, what="frames")
    state.close()
    n = state.demo_player.frames
    time.sleep(0.15)
    assert state.demo_player.frames == n and isinstance(state.pose_state, PoseState)
