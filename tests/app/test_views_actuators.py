"""The Actuators, Sweep and Replay views without a browser, against the reference page's
closed-form inverse kinematics written out here."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import viser.transforms as vtf
from browser import wait_for
from sessions import press, wait
from support import DEFAULT

from app.views.actuators import ActuatorsView
from app.views.charts import ActuatorHistory
from app.views.construction import ConstructionView
from app.views.pose import PoseView
from app.views.replay import MAX_BYTES, ReplayView
from app.views.sweep import SweepView
from hybridpm import Design, inverse_kinematics, reachability
from hybridpm.io.ikd import format_ikd, sample_rows
from hybridpm.kinematics.forward import assembly_modes
from hybridpm.model.legs import BRANCH_ANGLES


def closed_form_ik(design: Design, pose) -> np.ndarray:
    """Motors (deg) and pistons (mm) by the reference page's formulas, from R and t."""
    R = vtf.SO3.from_rpy_radians(pose[3], pose[4], pose[5]).as_matrix()
    return ik_from_frame(design, R, np.asarray(pose[:3]))


def ik_from_frame(design: Design, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    anchors = design.platform_points @ R.T + t
    c, s = np.cos(BRANCH_ANGLES), np.sin(BRANCH_ANGLES)
    motors = [
        math.degrees(math.atan2(anchors[v, 2], s[v] * anchors[v, 0] - c[v] * anchors[v, 1]))
        for v in (0, 2, 4)
    ]
    pistons = [float(np.linalg.norm(anchors[v] - design.base_points[v])) for v in (1, 3, 5)]
    return np.array(motors + pistons)


def test_moving_a_piston_moves_the_platform_and_the_pose_sliders_follow(session):
    panel, pose_view = session.view(ActuatorsView), session.view(PoseView)
    panel.sliders[3].value = 2150.0
    pose = session.state.pose
    # The pose found by forward kinematics gives back the inputs, the others held.
    np.testing.assert_allclose(
        closed_form_ik(DEFAULT, pose), [90, 90, 90, 2150, 2000, 2000], atol=1e-6
    )
    assert pose[2] > 2000.0 and abs(pose[3]) > 1e-3
    shown = [float(s.value) for s in pose_view.sliders]
    np.testing.assert_allclose(shown, [*pose[:3], *np.degrees(pose[3:])], atol=1e-9)
    assert session.state.actuators[3] == 2150.0  # the target handed in, not recomputed


def test_an_unreachable_target_leaves_the_last_good_pose_with_a_message(session, recorded):
    panel = session.view(ActuatorsView)
    before = session.state.pose.copy()
    panel.sliders[3].value = 3400.0  # the piston's maximum is 3000 mm
    text = panel.last_refusal
    assert "Piston 1 = 3400.00 mm is not reached" in text and "above the maximum 3000.00" in text
    np.testing.assert_array_equal(session.state.pose, before)
    assert panel.sliders[3].value == 2000.0
    got = float(re.search(r"at Piston 1 = ([\d.]+) mm", text).group(1))
    assert 2900.0 < got <= 3000.0
    assert recorded.notices[-1][0] == "Target not reached"
    count = len(recorded.notices)
    panel.sliders[3].value = 3410.0  # the same refusal again at once: not notified again
    assert len(recorded.notices) == count and "3410.00" in panel.step_status.content


def test_actuator_sliders_follow_every_other_pose_change(session):
    panel, pose_view = session.view(ActuatorsView), session.view(PoseView)

    def slider_values():
        return np.array([s.value for s in panel.sliders])

    pose_view.sliders[0].value = 300.0
    pose_view.sliders[4].value = 6.0
    np.testing.assert_allclose(
        slider_values(), closed_form_ik(DEFAULT, session.state.pose), atol=0.051
    )
    session.state.reset_position()
    np.testing.assert_allclose(slider_values(), [90, 90, 90, 2000, 2000, 2000])
    # A new stroke: the piston sliders span its limits (0.5 to 1.5 stroke) with room.
    box = session.view(ConstructionView).boxes["stroke"]
    box.value = 1500.0
    session.binder.settle(box)
    lo, hi = session.state.design.piston_range
    assert (lo, hi) == (750.0, 2250.0)
    assert all(s.min < lo and s.max > hi for s in panel.sliders[3:])
    np.testing.assert_allclose(
        slider_values(), closed_form_ik(session.state.design, session.state.pose), atol=0.051
    )


def test_moving_an_actuator_stops_the_demonstration(session):
    panel = session.view(ActuatorsView)
    session.state.start_demo()
    wait_for(lambda: np.linalg.norm(session.state.pose[:3] - DEFAULT.reset_pose[:3]) > 5.0)
    with session.state.lock:
        value = float(panel.sliders[3].value)
        target = round(value + (5.0 if value < 2000.0 else -5.0), 1)
    panel.sliders[3].value = target
    assert not session.state.demo_running
    assert abs(session.state.actuators[3] - target) < 1e-6
    assert session.state.log[-1].endswith("Stop demonstration (actuators moved by hand)") or any(
        "actuators moved by hand" in line for line in session.state.log
    )


def test_a_move_starting_outside_the_limits_may_bring_the_platform_back(session):
    panel = session.view(ActuatorsView)
    session.view(PoseView).sliders[2].value = 3100.0  # every piston above its maximum 3000
    assert not session.state.pose_state.reachable
    assert panel.move(3, 3050.0)
    for k in (3, 4, 5):
        assert panel.move(k, 2900.0)
    assert session.state.pose_state.reachable
    np.testing.assert_allclose(closed_form_ik(DEFAULT, session.state.pose)[3:], 2900.0, atol=1e-6)
    assert not panel.move(3, 3200.0)
    assert "above the maximum" in panel.last_refusal
    assert not panel.move(0, float("nan")) and "finite number" in panel.last_refusal


def test_assembly_modes_are_drawn_as_ghosts_and_cleared(session):
    panel = session.view(ActuatorsView)
    session.view(PoseView).sliders[0].value = 120.0
    actuators = closed_form_ik(DEFAULT, session.state.pose)
    press(panel.modes_button)
    assert panel.modes_button.disabled and panel.search_bar.visible
    wait(panel.search, timeout=60, what="the assembly modes")  # busy until shown
    n = panel.ghosts.count
    assert n > 0
    assert f"**{n + 1} assembly modes**" in panel.modes_text.content
    assert not panel.modes_button.disabled and not panel.search_bar.visible
    # Every ghost is another solution of the same inputs: by its frame in the scene.
    poses = []
    for frame in panel.ghosts.frames:
        R = vtf.SO3(np.asarray(frame.wxyz)).as_matrix()
        np.testing.assert_allclose(
            ik_from_frame(DEFAULT, R, np.asarray(frame.position)), actuators, atol=1e-6
        )
        poses.append(np.concatenate([frame.position, R.ravel()]))
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(poses) for b in poses[i + 1 :]]
    assert not gaps or min(gaps) > 1e-3
    # A search from other random starts finds as many modes.
    other = assembly_modes(
        DEFAULT, np.radians(actuators[:3]).tolist() + list(actuators[3:]), seed=11
    )
    assert len(other.pose) == n + 1
    # A pose change clears them; so does the hide button.
    session.view(PoseView).sliders[0].value = 130.0
    assert panel.ghosts.count == 0 and "cleared" in panel.modes_text.content
    press(panel.modes_button)
    wait_for(lambda: panel.ghosts.count == n, timeout=60, what="the modes again")
    press(panel.hide_button)
    assert panel.ghosts.count == 0 and panel.hide_button.disabled


def test_a_search_overtaken_by_a_pose_change_is_dropped(session):
    panel = session.view(ActuatorsView)
    press(panel.modes_button)
    session.view(PoseView).sliders[0].value = 50.0
    wait(panel.search, timeout=60, what="the search's end")
    assert panel.ghosts.count == 0 and "pose changed during the search" in panel.modes_text.content


def test_the_history_chart_holds_the_recent_actuator_values(session):
    history = session.view(ActuatorsView).history
    assert isinstance(history, ActuatorHistory)
    for x in (10.0, 20.0, 30.0):
        session.view(PoseView).sliders[0].value = x
    with session.state.lock:
        history.redraw()
    t, *series = history.chart.data
    assert np.all(np.diff(t) >= 0)
    np.testing.assert_allclose(
        [s[-1] for s in series], closed_form_ik(DEFAULT, session.state.pose), atol=1e-9
    )
    assert t[-1] - t[0] <= 20.0 + 1.0


def run_sweep(panel) -> None:
    press(panel.run_button)
    wait(panel.job, timeout=60, what="the sweep")


def test_the_sweep_plots_the_thesis_case_and_a_custom_choice(session):
    panel = session.view(SweepView)
    panel.case.value = "Piston 1"
    panel.piston_from.value, panel.piston_to.value, panel.steps.value = 1500.0, 2500.0, 11
    run_sweep(panel)
    x, px, py, pz, nx, ny, nz = panel.position_chart.data
    _, roll, pitch, yaw, nroll, npitch, nyaw = panel.orientation_chart.data
    np.testing.assert_allclose(x, np.linspace(1500.0, 2500.0, 11))
    tracked = np.column_stack([px, py, pz, np.radians([roll, pitch, yaw]).T])
    newton = np.column_stack([nx, ny, nz, np.radians([nroll, npitch, nyaw]).T])
    for pose, value in zip(tracked, x, strict=True):
        np.testing.assert_allclose(
            closed_form_ik(DEFAULT, pose), [90, 90, 90, value, 2000, 2000], atol=1e-6
        )
    gap = np.max(np.linalg.norm(tracked[:, :3] - newton[:, :3], axis=1))
    shown = float(re.search(r"position ([\d.e+-]+) mm", panel.summary.content).group(1))
    assert shown == pytest.approx(gap, rel=1e-2, abs=1e-12)
    assert "followed to the end" in panel.summary.content
    # A custom choice: Motor 2 and Piston 3 together, the others held.
    panel.case.value = "Custom"
    assert panel.custom_folder.visible
    panel.custom[1].value = panel.custom[5].value = True
    panel.motor_from.value, panel.motor_to.value = 80.0, 100.0
    panel.piston_from.value, panel.piston_to.value, panel.steps.value = 1900.0, 2100.0, 5
    run_sweep(panel)
    assert panel.result.actuators == (1, 5)
    x, px, py, pz, *_ = panel.position_chart.data
    _, roll, pitch, yaw, *_ = panel.orientation_chart.data
    tracked = np.column_stack([px, py, pz, np.radians([roll, pitch, yaw]).T])
    for i, pose in enumerate(tracked):
        expected = [90, 80 + 5 * i, 90, 2000, 2000, 1900 + 50 * i]
        np.testing.assert_allclose(closed_form_ik(DEFAULT, pose), expected, atol=1e-6)
    # The sample slider puts the platform at a sample of the sweep.
    panel.sample.value = 3
    np.testing.assert_allclose(
        closed_form_ik(DEFAULT, session.state.pose)[[1, 5]], [95, 2050], atol=1e-6
    )


def test_a_sweep_into_the_limits_stops_there_and_bad_settings_are_refused(session):
    panel = session.view(SweepView)
    panel.case.value = "Motor 1"
    panel.motor_from.value, panel.motor_to.value, panel.steps.value = 60.0, 175.0, 24
    run_sweep(panel)
    assert (
        "Tracking stopped" in panel.summary.content and "leaves the limits" in panel.summary.content
    )
    px = panel.position_chart.data[1]
    reached = np.isfinite(px)
    k = int(np.argmin(reached))
    assert 0 < k < 24 and not reached[k:].any()
    assert reachability(DEFAULT, panel.result.tracked[k - 1]).ok[0]
    panel.case.value = "Custom"
    before = panel.result
    press(panel.run_button)
    assert panel.result is before
    assert "Invalid sweep: tick at least one actuator" in session.state.log[-1]
    panel.case.value = "Piston 1"
    panel.steps.value = 1
    press(panel.run_button)
    assert "steps must be a whole number from 2" in session.state.log[-1]


def test_replay_applies_the_file_construction_and_refuses_bad_files(session):
    panel = session.view(ReplayView)
    other = Design(1200.0, 1600.0, 1800.0)
    poses = np.array([other.reset_pose + [10.0 * i, 0, 5.0 * i, 0, 0, 0.01 * i] for i in range(5)])
    rows = sample_rows(np.arange(5) * 0.1, poses, inverse_kinematics(other, poses))
    assert panel.load("other.ikd", format_ikd(other, rows).encode())
    boxes = session.view(ConstructionView).boxes
    assert [boxes[f].value for f in ("inner_radius", "outer_radius", "stroke")] == [
        1200.0,
        1600.0,
        1800.0,
    ]
    assert "construction was applied" in panel.info.content and not panel.play_button.disabled
    np.testing.assert_allclose(session.state.pose, poses[0], atol=1e-12)
    panel.time_slider.value = 0.25
    np.testing.assert_allclose(session.state.pose, poses[2], atol=1e-12)
    np.testing.assert_allclose(closed_form_ik(other, session.state.pose), rows[2, 7:], atol=1e-9)
    # Refused: too large, no samples, malformed; the file opened before stays.
    assert not panel.load("huge.ikd", b"#" * (MAX_BYTES + 1))
    assert "File too large" in session.state.log[-1]
    assert not panel.load("empty.ikd", format_ikd(DEFAULT, np.zeros((0, 13))).encode())
    assert "holds no samples" in session.state.log[-1]
    bad = format_ikd(DEFAULT, rows) + "0.5 0 abc 2000 0 0 0 90 90 90 2000 2000 2000\n"
    assert not panel.load("broken.ikd", bad.encode())
    assert "broken.ikd: line 12: y is not a number: 'abc'" in session.state.log[-1]
    assert session.state.replay.name == "other.ikd"


def test_a_file_name_is_shown_as_text_not_markup(session):
    panel = session.view(ReplayView)
    poses = np.array([DEFAULT.reset_pose] * 2)
    rows = sample_rows([0.0, 0.1], poses, inverse_kinematics(DEFAULT, poses))
    name = '<iframe srcdoc="<script>alert(1)</script>"></iframe>{alert(2)}ok.ikd'
    assert panel.load(name, format_ikd(DEFAULT, rows).encode())
    info = panel.info.content
    # Every character that could open markup or an expression is escaped.
    assert re.search(r"(?<!\\)[<>{}`]", info.replace("**", "")) is None
    assert r"\<iframe srcdoc\=\"\<script\>alert\(1\)\<\/script\>\"\>" in info


def test_playing_to_the_end_draws_the_recorded_actuators(session):
    panel = session.view(ReplayView)
    poses = np.array([DEFAULT.reset_pose + [20.0 * i, 0, 0, 0, 0, 0] for i in range(12)])
    rows = sample_rows(np.arange(12) / 30.0, poses, inverse_kinematics(DEFAULT, poses))
    assert panel.load("short.ikd", format_ikd(DEFAULT, rows).encode())
    press(panel.play_button)
    assert panel.play_button.disabled and not panel.pause_button.disabled
    wait_for(
        lambda: any("Replay of short.ikd finished" in line for line in session.state.log),
        what="the end",
    )
    # The player stops with its end handled (buttons, slider and chart in one change).
    wait_for(lambda: not session.state.replay_playing, what="the player to stop")
    assert not panel.play_button.disabled
    t, *series = panel.chart.data
    np.testing.assert_allclose(t, rows[:, 0])
    np.testing.assert_allclose(np.array(series).T, rows[:, 7:13])
    assert panel.time_slider.value == pytest.approx(rows[-1, 0], abs=1e-9)


def test_assembly_modes_at_zero_height_end_with_a_message(session):
    panel = session.view(ActuatorsView)
    session.state.set_pose(np.zeros(6))  # the platform in the base plane: z = 0
    press(panel.modes_button)
    wait(panel.search, timeout=60, what="the search's end")
    wait_for(lambda: not panel.search_bar.visible, what="the search bar to go")
    assert not panel.modes_button.disabled
    assert "could not be found" in panel.modes_text.content
    assert any("Assembly modes not found" in line for line in session.state.log)
