"""The views of the Explore and Data modes and those above and below them, without a browser:
handles are set from Python (which runs their callbacks at once) on a session drawn on a
viser server's own GUI and scene."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scenes import ball_centres, rod_ends
from sessions import typed
from support import DEFAULT

from app.views.construction import ConstructionView
from app.views.efforts import EffortsView, moving_efforts
from app.views.file import FileView
from app.views.log import LINES_SHOWN, LogView
from app.views.parts import design_parts
from app.views.pose import PoseView
from app.views.readouts import ReadoutsView
from app.views.scene import BAD_COLOR, BODIES, RODS, SceneView
from app.views.share import ShareView
from hybridpm import Design, inverse_kinematics
from hybridpm.dynamics import MassProperties, inverse_dynamics
from hybridpm.dynamics.statics import holding_efforts
from hybridpm.io.ikd import parse_ikd
from hybridpm.io.statecode import decode_state
from hybridpm.kinematics.trajectory import from_samples
from hybridpm.model import meshes
from hybridpm.model.pose import platform_anchors

GRAVITY = 9.81


def test_slider_values_drive_the_readouts_and_the_scene(session):
    pose_view, readouts = session.view(PoseView), session.view(ReadoutsView)
    mechanism = session.view(SceneView).mechanism
    values = [250.0, -120.0, 1800.0, 5.0, -4.0, 20.0]
    for slider, v in zip(pose_view.sliders, values, strict=True):
        slider.value = v
    pose = np.array(values[:3] + [math.radians(v) for v in values[3:]])
    act = inverse_kinematics(DEFAULT, pose)
    np.testing.assert_allclose(session.state.pose, pose)
    motors = ", ".join(f"{v:.2f}" for v in np.degrees(act[:3]))
    assert readouts.motors.value == motors + " deg"
    assert readouts.pistons.value == ", ".join(f"{v:.2f}" for v in act[3:]) + " mm"
    A = platform_anchors(DEFAULT.platform_points, pose)
    np.testing.assert_allclose(mechanism.platform.position, pose[:3])
    # Each leg's rod runs along the leg, from where it starts to the anchor A_v, and the
    # body turns with it at the U-joint; the ball sits on A_v.
    legs = mechanism.legs
    np.testing.assert_allclose(rod_ends(legs), A, atol=1e-6)
    np.testing.assert_allclose(ball_centres(mechanism), A, atol=1e-3)  # float32 in the scene
    np.testing.assert_allclose(legs.batched_positions[BODIES], DEFAULT.base_points, rtol=1e-6)
    np.testing.assert_array_equal(legs.batched_wxyzs[BODIES], legs.batched_wxyzs[RODS])
    # Out of limits: a leg turns red (body, rod and ball) and the status names the limit.
    pose_view.sliders[2].value = 3500.0
    bad = session.state.pose_state.bad_legs
    assert bad[1] and bad.any()
    for colors in (
        legs.batched_colors[BODIES],
        legs.batched_colors[RODS],
        mechanism.balls.batched_colors,
    ):
        np.testing.assert_array_equal(np.all(colors == BAD_COLOR, axis=1), bad)
    assert "Piston 1" in readouts.status.content and "above the maximum" in readouts.status.content
    pose_view.sliders[2].value = 2000.0  # back within the limits: no leg red
    assert not np.any(np.all(legs.batched_colors == BAD_COLOR, axis=1))
    assert not np.any(np.all(mechanism.balls.batched_colors == BAD_COLOR, axis=1))


def test_sessions_of_one_design_draw_its_parts_built_once(make_session, monkeypatch):
    built = []
    original = meshes.universal_joints
    monkeypatch.setattr(meshes, "universal_joints", lambda d: built.append(d) or original(d))
    design = Design(1010.0, 1490.0, 1990.0)  # drawn by no other test
    sessions = [make_session(design=design), make_session(design=design)]
    assert built == [design]
    expected = original(design)
    for s in sessions:
        joints = s.view(SceneView).mechanism.joints
        np.testing.assert_allclose(joints.vertices, expected.vertices, rtol=1e-6)
        np.testing.assert_array_equal(joints.faces, expected.faces)
    kept = design_parts(design)["ujoints"]
    assert not kept.vertices.flags.writeable and not kept.faces.flags.writeable
    # Another construction is drawn with its own parts (by the last session made: the
    # sessions share one scene, whose nodes are the last one's).
    sessions[1].state.set_design(DEFAULT)
    joints = sessions[1].view(SceneView).mechanism.joints
    np.testing.assert_allclose(joints.vertices, original(DEFAULT).vertices, rtol=1e-6)


def test_a_typed_angle_stays_as_typed_and_other_poses_show_in_degrees(session):
    pose_view = session.view(PoseView)
    # Degrees read back from radians differ in the last digit for these: 3.0000000000000004.
    typed_values = [3.0, -3.0, 6.0]
    assert all(math.degrees(math.radians(v)) != v for v in typed_values)
    for slider, v in zip(pose_view.sliders[3:], typed_values, strict=True):
        slider.value = v
    assert [s.value for s in pose_view.sliders[3:]] == typed_values
    np.testing.assert_array_equal(session.state.pose[3:], np.radians(typed_values))
    # A pose from elsewhere (the state's, not typed) shows as its degrees.
    pose = DEFAULT.reset_pose + [10.0, 0, 0, math.radians(4.0), 0.01, -0.02]
    session.state.set_pose(pose)
    assert [s.value for s in pose_view.sliders] == [10.0, 0.0, DEFAULT.reset_pose[2]] + [
        math.degrees(a) for a in pose[3:]
    ]


def test_a_pose_beyond_a_sliders_range_or_not_finite_is_refused(session, recorded):
    pose_view = session.view(PoseView)
    pose_view.sliders[0].value = 120.0
    before = session.state.pose.copy()
    pose_view.sliders[0].value = float("nan")
    assert np.array_equal(session.state.pose, before)
    assert session.state.log[-1].endswith(
        "pose values must be finite numbers; the last pose is kept"
    )
    assert pose_view.sliders[0].value == 120.0
    assert recorded.notices[-1][0] == "Invalid pose" and recorded.notices[-1][2] == "red"


def test_the_singularity_readout_names_the_class_and_warns_on_entering(session, recorded):
    readouts = session.view(ReadoutsView)
    assert readouts.bar.color == "green" and readouts.warning.content == ""
    # The bar in whole percent of the inverse condition number.
    for z in (1800.0, 2300.0):
        session.state.set_pose([50.0, -30.0, z, 0.05, 0.0, 0.1])
        ic = session.state.pose_state.inverse_condition
        assert readouts.bar.value == round(100 * ic) and f"{ic:.3f}" in readouts.singularity.content
    # Second kind: roll -30 deg at z = 500 puts anchor 1 on motor 1's radial axis.
    session.state.set_pose([0.0, 400.0, 500.0, math.radians(-30.0), 0.0, 0.0])
    assert "Singularity**: second kind" in readouts.singularity.content
    assert readouts.bar.color == "red" and readouts.bar.value == pytest.approx(0.0, abs=1e-6)
    assert "at a singularity of the second kind" in readouts.warning.content
    assert any("Warning: The pose is at a singularity" in line for line in session.state.log)
    assert recorded.notices[-1][0] == "Near a singularity" and recorded.notices[-1][2] == "yellow"
    count = len(recorded.notices)
    session.state.set_pose([0.0, 400.0, 501.0, math.radians(-30.0), 0.0, 0.0])
    assert len(recorded.notices) == count  # still near: not announced again
    session.state.reset_position()
    assert readouts.warning.content == "" and readouts.bar.color == "green"


def test_an_invalid_construction_is_refused_and_a_valid_one_taken(session):
    construction, pose_view = session.view(ConstructionView), session.view(PoseView)
    typed(session, construction.boxes["outer_radius"], 900.0)
    assert (
        "outer_radius (900) must be greater than inner_radius (1000)"
        in construction.message.content
    )
    assert session.state.design.outer_radius == 1500.0
    assert construction.boxes["outer_radius"].value == 1500.0
    typed(session, construction.boxes["stroke"], 1000.0)
    assert session.state.design.stroke == 1000.0 and pose_view.sliders[2].max == 2000.0
    typed(session, construction.boxes["inner_radius"], 1200.0)
    assert construction.message.content == ""
    np.testing.assert_allclose(
        session.state.actuators, inverse_kinematics(Design(1200, 1500, 1000), session.state.pose)
    )


def test_a_construction_value_is_applied_only_when_typing_pauses(session):
    box = session.view(ConstructionView).boxes["outer_radius"]
    # Typing 1200 key by key sends 1, 12, 120, 1200: none is applied or refused meanwhile.
    for partial in (1.0, 12.0, 120.0, 1200.0):
        box.value = partial
        assert session.state.design.outer_radius == 1500.0
        assert box.value == partial
    assert not any("Invalid construction" in line for line in session.state.log)
    session.binder.settle(box)
    assert session.state.design.outer_radius == 1200.0
    assert session.state.log[-1].endswith("Outer radius changed to: 1200 mm")


def test_sample_data_records_and_save_downloads_the_file(session, recorded):
    file_view, pose_view = session.view(FileView), session.view(PoseView)
    file_view.sample_toggle.value = True
    for x in (120.0, 240.0, 360.0):
        pose_view.sliders[0].value = x
    file_view.sample_toggle.value = False
    assert file_view.sample_count.value == 3
    file_view.save_button.value = True
    name, data = recorded.downloads[-1]
    assert name == "untitled.ikd"
    samples = parse_ikd(data.decode())
    np.testing.assert_allclose(samples.samples[:, 1], [120, 240, 360])
    assert session.state.log[-1].endswith("Data saved to: untitled.ikd (3 samples)")
    typed(session, file_view.file_name, "run 2")
    assert file_view.file_name.value == "run 2.ikd" == session.state.file_name
    typed(session, file_view.file_name, "a/b")
    assert file_view.file_name.value == "run 2.ikd"
    assert "cannot name a file" in session.state.log[-1]
    file_view.clear_button.value = True
    assert file_view.sample_count.value == 0


def test_the_demonstration_toggle_starts_and_stops_it(session):
    pose_view = session.view(PoseView)
    pose_view.demo_toggle.value = True
    assert session.state.demo_running
    pose_view.demo_toggle.value = False
    assert not session.state.demo_running and not pose_view.demo_toggle.value
    assert session.state.log[-1].endswith("Stop demonstration (toggle)")
    # A refused start puts the box back.
    session.state.set_design(
        DEFAULT.with_changes(motor_range=(math.radians(100), math.radians(110)))
    )
    pose_view.demo_toggle.value = True
    assert not session.state.demo_running and not pose_view.demo_toggle.value


def test_the_log_shows_the_last_lines_as_text_even_with_backticks(session):
    log = session.view(LogView)
    name = "```\n# <script>alert(1)</script> ``` x"
    session.state.say(f"Data filename changed to: {name}")
    text = log.text.content
    fence = text.split("\n", 1)[0]
    assert set(fence) == {"`"} and len(fence) > 3
    body = text[len(fence) + 1 : -len(fence) - 1]
    assert fence not in body  # no line inside can close the block
    assert body.endswith(session.state.log[-1])
    for i in range(20):
        session.state.say(f"line {i}")
    assert log.text.content.count("line ") == LINES_SHOWN


def core_massprops(platform=100.0, payload=0.0, offset=(0.0, 0.0, 0.0)):
    return MassProperties.uniform(
        platform,
        DEFAULT.outer_radius / 1000.0,
        payload=payload,
        payload_com=np.array(offset) / 1000.0,
    )


def test_live_efforts_at_the_reset_pose_carry_the_weight_on_the_pistons(session):
    efforts = session.view(EffortsView)
    session.state.settle()
    np.testing.assert_allclose(efforts.holding[:3], 0.0, atol=1e-9)
    np.testing.assert_allclose(efforts.holding[3:], 100.0 * GRAVITY / 3, rtol=1e-12)
    assert efforts.moving is None
    assert f"| Piston 2 (N) | {100.0 * GRAVITY / 3:.1f} |" in efforts.table.content
    assert "| Motor 1 (N m) | 0.00 |" in efforts.table.content


def test_live_efforts_follow_the_pose_and_the_load(session):
    efforts = session.view(EffortsView)
    pose = np.array([100.0, -50.0, 1900.0, 0.03, -0.02, 0.09])
    session.state.set_pose(pose)
    session.state.settle()
    np.testing.assert_allclose(
        efforts.holding, holding_efforts(DEFAULT, core_massprops(), pose), rtol=1e-10
    )
    session.state.set_load("payload_mass", 40.0)
    session.state.set_load("payload_offset", (10.0, -20.0, 50.0))
    expected = holding_efforts(DEFAULT, core_massprops(payload=40.0, offset=(10, -20, 50)), pose)
    np.testing.assert_allclose(efforts.holding, expected, rtol=1e-10)
    assert f"| Piston 1 (N) | {round(expected[3], 1) + 0.0:.1f} |" in efforts.table.content


def test_moving_efforts_are_the_dynamics_through_the_last_three_poses():
    rate = 30.0
    rng = np.random.default_rng(3)
    pose = DEFAULT.reset_pose + [50.0, -30.0, 40.0, 0.05, -0.03, 0.1]
    delta = rng.uniform(-3.0, 3.0, (2, 6)) * [1.0, 1.0, 1.0, 0.01, 0.01, 0.01]
    poses = np.array([pose, pose + delta[0], pose + delta[0] + delta[1]])
    shown = poses.copy()
    shown[1, 5] += 2 * np.pi  # angles as a wrapping display would give them
    shown[2, 3] -= 2 * np.pi
    # Independent route: the spline through three samples is their parabola.
    expected = inverse_dynamics(DEFAULT, core_massprops(), from_samples(np.arange(3) / rate, poses))
    np.testing.assert_allclose(
        moving_efforts(DEFAULT, core_massprops(), shown, rate),
        expected.efforts[-1],
        rtol=1e-8,
        atol=1e-6,
    )
    with pytest.raises(ValueError, match="three poses"):
        moving_efforts(DEFAULT, core_massprops(), shown[:2], rate)


def test_the_demonstration_shows_the_moving_efforts(session):
    from browser import wait_for

    efforts = session.view(EffortsView)
    session.state.start_demo()
    try:
        wait_for(lambda: efforts.moving is not None, what="moving efforts")
    finally:
        session.state.stop_demo("test")
    assert "moving" in efforts.table.content
    session.view(PoseView).sliders[0].value = 10.0
    session.state.settle()
    assert efforts.moving is None and "moving" not in efforts.table.content


def test_the_share_code_holds_the_construction_and_the_settled_pose(session):
    share, pose_view = session.view(ShareView), session.view(PoseView)
    assert decode_state(share.code.value)[0] == DEFAULT
    typed(session, session.view(ConstructionView).boxes["outer_radius"], 1600.0)
    for slider, v in zip(pose_view.sliders, [120.0, 40.0, 1700.0, 3.0, 0.0, -8.0], strict=True):
        slider.value = v
    session.state.settle()
    design, pose, tool = decode_state(share.code.value)
    assert design == session.state.design and design.outer_radius == 1600.0 and tool is None
    np.testing.assert_array_equal(pose, session.state.pose)
    share.copy.value = True  # what viser sets on a click: the copy is said in the log
    assert any("Share link copied" in line for line in session.state.log)
