"""The Workspace tab without a browser (workspace, accuracy, yaw range, the thesis's figures),
compared with the core called here and with routes of their own (binary erosion for the
boundary nodes, finite differences of the inverse kinematics for the error covariance, the
closed form of the home orientation)."""

from __future__ import annotations

import io
import math
import time

import numpy as np
import pytest
import trimesh
from browser import wait_for
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage
from sessions import press, typed, wait
from support import DEFAULT, assert_closed_and_oriented, enclosed_volume, reachable_poses
from viser.transforms import SO3

from app.views.accuracy import ELLIPSOID_SIZE, AccuracyView
from app.views.construction import ConstructionView
from app.views.figures import PLOT_SAMPLES, FiguresView
from app.views.pose import PoseView
from app.views.shapes import exaggeration
from app.views.workspace import (
    MM3_PER_M3,
    SURFACE_FILE,
    YAW_INTERVAL,
    YAW_STEPS,
    WorkspaceView,
    YawRangeView,
)
from hybridpm import inverse_kinematics
from hybridpm.analysis.accuracy import error_ellipsoid
from hybridpm.analysis.limits import check_limits
from hybridpm.analysis.orientation import yaw_range
from hybridpm.analysis.workspace import constant_orientation_workspace

#: The lowest resolution offered: the fastest workspace.
FAST = "24"


# ------------------------------------------------------------------ workspace


def compute(panel) -> None:
    """Start a workspace computation and wait for its result."""
    assert panel.compute()
    wait(panel.job, timeout=60, what="the workspace")


def set_design(session, **fields) -> None:
    for field, value in fields.items():
        typed(session, session.view(ConstructionView).boxes[field], value)


def test_the_shown_workspace_is_the_cores_and_progress_reaches_100(session):
    panel = session.view(WorkspaceView)
    panel.resolution.value = FAST
    pose = np.array([0.0, 0.0, 2000.0, math.radians(8.0), math.radians(-3.0), math.radians(20.0)])
    session.state.set_pose(pose)
    session.state.settle()
    assert panel.compute()
    # A second click while it runs starts nothing.
    assert not panel.compute()
    assert session.state.log[-1].endswith("Workspace: a computation is already running")
    seen = []
    while panel.job.busy:
        seen.append(panel.progress.value)
        time.sleep(0.01)
    seen.append(panel.progress.value)
    assert seen == sorted(seen) and seen[-1] == 100.0 and not panel.compute_button.disabled
    core = constant_orientation_workspace(DEFAULT, pose[3:], int(FAST))
    ws = panel.result.workspace
    np.testing.assert_array_equal(ws.inside, core.inside)
    np.testing.assert_array_equal(ws.orientation, pose[3:])
    assert ws.volume == core.volume and ws.volume_error == core.volume_error
    np.testing.assert_array_equal(ws.bounds, core.bounds)
    shown = panel.summary.content
    assert f"{core.volume / MM3_PER_M3:.4g} m³ ± {core.volume_error / MM3_PER_M3:.2g} m³" in shown
    for axis, (lo, hi) in zip("xyz", core.bounds, strict=True):
        assert f"{axis} {lo:.1f} .. {hi:.1f}" in shown
    assert panel.stale.content == ""
    # Another orientation: the workspace shown is marked out of date.
    session.view(PoseView).sliders[3].value = 0.0
    assert "orientation changed" in panel.stale.content


def test_every_point_of_the_cloud_passes_the_limits_and_the_surface_encloses_the_volume(
    session,
):
    panel = session.view(WorkspaceView)
    panel.resolution.value = FAST
    session.state.set_pose(np.array([0.0, 0.0, 2000.0, math.radians(5.0), 0.0, 0.0]))
    session.state.settle()
    compute(panel)
    result = panel.result
    ws = result.workspace
    # The points are the reachable nodes with an unreachable (or off-grid) face neighbour.
    six = ndimage.generate_binary_structure(3, 1)
    edge = ws.inside & ~ndimage.binary_erosion(ws.inside, six, border_value=0)
    idx = np.nonzero(edge)
    expected = np.stack([ws.axes[k][idx[k]] for k in range(3)], axis=1)
    np.testing.assert_array_equal(result.points, expected)
    np.testing.assert_array_equal(panel.cloud.points, result.points.astype(np.float32))
    poses = np.concatenate([result.points, np.broadcast_to(ws.orientation, (len(expected), 3))], 1)
    assert len(poses) > 100 and check_limits(DEFAULT, poses).ok.all()
    # Each of them has a neighbour one grid step away that fails the detailed check or lies
    # outside the search box (where nothing is reachable).
    h = ws.cell
    outside = np.zeros(len(poses), dtype=bool)
    for k in range(3):
        for sign in (-1.0, 1.0):
            step = poses.copy()
            step[:, k] += sign * h[k]
            off = (step[:, k] < ws.box[k, 0]) | (step[:, k] > ws.box[k, 1])
            outside |= off | ~check_limits(DEFAULT, step).ok
    assert outside.all()
    assert_closed_and_oriented(result.faces)
    # The surface runs half a cell outside the boundary nodes at most: its volume is the
    # workspace's to within the boundary layer of half a cell.
    volume = enclosed_volume(result.vertices, result.faces)
    assert abs(volume - ws.volume) < 0.5 * np.max(h) * 2 * np.sum(
        [np.ptp(ws.bounds[a]) * np.ptp(ws.bounds[b]) for a, b in ((0, 1), (1, 2), (0, 2))]
    )
    np.testing.assert_array_equal(panel.surface.vertices, result.vertices.astype(np.float32))


def test_the_drawn_surface_downloads_as_an_stl_of_it_in_mm(session, recorded):
    panel = session.view(WorkspaceView)
    assert panel.save_button.disabled
    panel.save_surface()  # nothing computed yet: said, nothing downloaded
    assert "No surface to save" in session.state.log[-1] and recorded.downloads == []
    panel.resolution.value = FAST
    compute(panel)
    assert not panel.save_button.disabled
    press(panel.save_button)
    ((name, data),) = recorded.downloads
    assert name == SURFACE_FILE and SURFACE_FILE in session.state.log[-1]
    back = trimesh.load(io.BytesIO(data), file_type="stl", process=False)
    r = panel.result
    corners = r.vertices[r.faces]  # mm, as drawn
    np.testing.assert_allclose(back.vertices[back.faces], corners, rtol=1e-6)
    assert back.volume == pytest.approx(enclosed_volume(r.vertices, r.faces), rel=1e-6)
    # Tilted beyond the joints' cones: an empty workspace has no surface to save.
    session.state.set_pose(np.array([0.0, 0.0, 2000.0, math.radians(80.0), 0.0, 0.0]))
    compute(panel)
    assert panel.save_button.disabled


def test_an_empty_workspace_says_so_and_draws_nothing(session):
    panel = session.view(WorkspaceView)
    panel.resolution.value = FAST
    # Tilted beyond the spherical joints' cone: nothing is reachable.
    tilted = np.array([0.0, 0.0, 2000.0, math.radians(80.0), 0.0, 0.0])
    session.state.set_pose(tilted)
    session.state.settle()
    compute(panel)
    assert constant_orientation_workspace(DEFAULT, tilted[3:], int(FAST)).volume == 0.0
    assert panel.result.workspace.volume == 0.0 and len(panel.result.points) == 0
    assert panel.surface is None and panel.cloud is None
    assert "no position is reachable" in panel.summary.content
    assert panel.progress.value == 100.0
    session.state.set_pose(DEFAULT.reset_pose)
    session.state.settle()
    compute(panel)
    assert panel.surface is not None and panel.cloud is not None


def test_show_and_draw_choices_set_the_nodes_visibility(session):
    panel = session.view(WorkspaceView)
    if panel.result is None:
        panel.resolution.value = FAST
        compute(panel)
    panel.show.value = True
    panel.draw_as.value = "Points"
    assert panel.frame.visible and panel.cloud.visible and not panel.surface.visible
    panel.draw_as.value = "Surface"
    assert panel.surface.visible and not panel.cloud.visible
    panel.show.value = False
    assert not panel.frame.visible
    panel.show.value = True
    panel.draw_as.value = "Surface and points"
    assert panel.frame.visible and panel.cloud.visible and panel.surface.visible


def test_the_option_recomputes_when_the_construction_changes(session):
    panel = session.view(WorkspaceView)
    panel.resolution.value = FAST
    session.state.set_pose(DEFAULT.reset_pose)
    session.state.settle()
    compute(panel)
    panel.auto.value = False
    set_design(session, stroke=1800.0)
    assert not panel.job.busy and "construction changed" in panel.stale.content
    # Ticking the option catches up at once.
    panel.auto.value = True
    wait(panel.job, timeout=60, what="the recomputation")
    assert panel.result.design == session.state.design and panel.result.design.stroke == 1800.0
    set_design(session, outer_radius=1600.0)
    assert panel.job.busy
    wait(panel.job, timeout=60, what="the recomputation")
    assert panel.result.design.outer_radius == 1600.0 and panel.stale.content == ""
    core = constant_orientation_workspace(session.state.design, session.state.pose[3:], int(FAST))
    assert panel.result.workspace.volume == core.volume
    panel.auto.value = False
    set_design(session, outer_radius=1500.0, stroke=2000.0)
    assert session.state.design == DEFAULT


# ------------------------------------------------------------------ accuracy


@settings(max_examples=200, deadline=None)
@given(largest=st.floats(1e-9, 1e9), target=st.floats(1e-3, 1e6))
def test_exaggeration_is_the_largest_1_2_5_factor_that_fits(largest, target):
    f = exaggeration(largest, target)
    mantissa = f / 10.0 ** math.floor(math.log10(f) + 1e-9)
    assert min(abs(mantissa - m) for m in (1.0, 2.0, 5.0)) < 1e-9
    assert f * largest <= target * (1 + 1e-9)
    assert f * largest > target / 2.5 * (1 - 1e-9)


def pose_covariance_by_finite_differences(design, pose, motor_sigma, piston_sigma):
    """Position error covariance from the IK alone: dq = A dp, so dp = A^-1 dq."""
    eps = 1e-6 * np.array([1000.0, 1000.0, 1000.0, 1.0, 1.0, 1.0])
    A = np.empty((6, 6))
    for j in range(6):
        step = np.zeros(6)
        step[j] = eps[j]
        A[:, j] = (
            inverse_kinematics(design, pose + step) - inverse_kinematics(design, pose - step)
        ) / (2 * eps[j])
    B = np.linalg.inv(A) * np.array([motor_sigma] * 3 + [piston_sigma] * 3)
    return (B @ B.T)[:3, :3]


@settings(
    max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(pose=reachable_poses())
def test_the_drawn_ellipsoid_is_the_error_covariance_at_the_platform(session, pose):
    panel = session.view(AccuracyView)
    panel.live.value = True
    panel.show_ellipsoid.value = True
    typed(session, panel.motor_sigma, 0.02)
    typed(session, panel.piston_sigma, 0.05)
    session.state.set_pose(pose)
    session.state.settle()
    e = error_ellipsoid(DEFAULT, pose, math.radians(0.02), 0.05)
    # From the drawing: the frame's rotation and the mesh's scale, undone by the factor.
    turn = SO3(np.asarray(panel.frame.wxyz)).as_matrix()
    axes = np.asarray(panel.mesh.scale) / panel.factor
    drawn = turn @ np.diag(axes**2) @ turn.T
    fd = pose_covariance_by_finite_differences(DEFAULT, pose, math.radians(0.02), 0.05)
    np.testing.assert_allclose(drawn, fd, rtol=1e-4, atol=1e-6 * np.max(axes) ** 2)
    np.testing.assert_allclose(panel.frame.position, pose[:3], atol=1e-9)
    assert panel.mesh.visible and panel.frame.visible
    shown = panel.text.content
    assert f"position {e.position_worst:.4g} mm" in shown
    assert f"orientation {math.degrees(e.orientation_worst):.4g}°" in shown
    assert f"drawn enlarged {panel.factor:g}×" in shown
    assert np.max(axes) * panel.factor <= ELLIPSOID_SIZE * DEFAULT.inner_radius * (1 + 1e-9)


def test_live_off_waits_for_the_button_and_bad_sigmas_are_refused(session):
    panel = session.view(AccuracyView)
    panel.live.value = True
    typed(session, panel.motor_sigma, 0.01)
    typed(session, panel.piston_sigma, 0.01)
    session.state.set_pose(DEFAULT.reset_pose)
    session.state.settle()
    before = panel.text.content
    panel.live.value = False
    session.view(PoseView).sliders[3].value = 10.0
    assert panel.text.content == before
    panel.update()  # what the Update ellipsoid button runs
    moved = error_ellipsoid(DEFAULT, session.state.pose, math.radians(0.01), 0.01)
    assert f"position {moved.position_worst:.4g} mm" in panel.text.content
    assert panel.text.content != before
    shown = panel.text.content
    for handle, bad, name in (
        (panel.motor_sigma, -1.0, "Motor sigma must be a finite number >= 0 deg, got -1"),
        (panel.piston_sigma, float("nan"), "Piston sigma must be a finite number >= 0 mm"),
    ):
        typed(session, handle, bad)
        assert (
            name in session.state.log[-1]
            and "the previous values are kept" in session.state.log[-1]
        )
        assert panel.sigmas == (0.01, 0.01) and handle.value == 0.01
        assert panel.text.content == shown
    # Both zero: no error, nothing drawn.
    typed(session, panel.motor_sigma, 0.0)
    typed(session, panel.piston_sigma, 0.0)
    assert panel.factor is None and not panel.mesh.visible
    assert "position 0 mm" in panel.text.content
    typed(session, panel.motor_sigma, 0.01)
    typed(session, panel.piston_sigma, 0.01)
    assert panel.mesh.visible
    panel.live.value = True
    session.view(PoseView).sliders[3].value = 0.0


# ------------------------------------------------------------------ yaw range and plots


def test_the_yaw_readout_is_the_cores_at_the_current_position(session):
    panel = session.view(YawRangeView)
    pose = np.array([200.0, -100.0, 1900.0, math.radians(4.0), 0.0, math.radians(30.0)])
    session.state.set_pose(pose)
    session.state.settle()
    wait_for(
        lambda: panel.yaw is not None and np.array_equal(panel.yaw[0], pose[:3]),
        what="the yaw range here",
    )
    wait(panel.job, timeout=20, what="the yaw range shown")  # busy until its text is written
    yr = yaw_range(DEFAULT, pose[:3], steps=YAW_STEPS)
    assert panel.yaw[1] == yr and not yr.full
    finest = yaw_range(DEFAULT, pose[:3])  # the core's default: machine precision
    assert abs(yr.low - finest.low) < 1e-9 and abs(yr.high - finest.high) < 1e-9
    low, high = math.degrees(yr.low), math.degrees(yr.high)
    assert f"{low:.2f}° .. {high:.2f}° (span {high - low:.2f}°)" in panel.text.content
    # The ends are the limits of the yaw turn with roll = pitch = 0 at this position.
    ends = np.array([[*pose[:3], 0.0, 0.0, yaw] for yaw in (yr.low, yr.high)])
    assert check_limits(DEFAULT, ends + [0, 0, 0, 0, 0, 1e-6] * np.array([[1], [-1]])).ok.all()
    assert not check_limits(DEFAULT, ends + [0, 0, 0, 0, 0, 1e-3] * np.array([[-1], [1]])).ok.any()
    # Only the position matters: turning the platform computes nothing new (its request
    # comes through a coalescer, after at most one YAW_INTERVAL).
    shown = panel.yaw
    session.view(PoseView).sliders[5].value = -10.0
    session.state.settle()
    time.sleep(2 * YAW_INTERVAL)
    wait(panel.job, timeout=20, what="the yaw job to end")
    assert panel.yaw is shown


def test_the_plots_are_the_inverse_kinematics_over_roll_and_z(session):
    panel = session.view(FiguresView)
    typed(session, panel.inputs["roll"], (-30.0, 30.0))
    typed(session, panel.inputs["z"], (1000.0, 3000.0))
    session.state.set_pose(DEFAULT.reset_pose)
    session.state.settle()
    panel._redraw.flush()
    x, *series = panel.z_chart.data
    np.testing.assert_allclose(x, np.linspace(1000.0, 3000.0, PLOT_SAMPLES))
    # Home orientation above the centre: every motor at 90 degrees, every piston at z.
    np.testing.assert_allclose(series[:3], 90.0, atol=1e-12)
    np.testing.assert_allclose(series[3:], np.broadcast_to(x, (3, PLOT_SAMPLES)), rtol=1e-14)
    pose = np.array([150.0, 80.0, 2100.0, 0.0, math.radians(6.0), math.radians(-12.0)])
    session.state.set_pose(pose)
    session.state.settle()
    panel._redraw.flush()
    rolls, *series = panel.roll_chart.data
    np.testing.assert_allclose(rolls, np.linspace(-30.0, 30.0, PLOT_SAMPLES))
    # The middle sample is the current pose (roll 0): its values are the readouts'.
    middle = np.array(series)[:, PLOT_SAMPLES // 2]
    np.testing.assert_allclose(middle[:3], np.degrees(session.state.actuators[:3]), rtol=1e-12)
    np.testing.assert_allclose(middle[3:], session.state.actuators[3:], rtol=1e-12)
    poses = np.tile(pose, (PLOT_SAMPLES, 1))
    poses[:, 3] = np.radians(rolls)
    ik = inverse_kinematics(DEFAULT, poses)
    np.testing.assert_allclose(np.array(series)[:3].T, np.degrees(ik[:, :3]), rtol=1e-12)
    np.testing.assert_allclose(np.array(series)[3:].T, ik[:, 3:], rtol=1e-12)
    # A reversed range is refused and the last one kept.
    typed(session, panel.inputs["z"], (2500.0, 1500.0))
    assert "z range must be two finite numbers, from < to (mm)" in session.state.log[-1]
    assert tuple(panel.inputs["z"].value) == (1000.0, 3000.0)
