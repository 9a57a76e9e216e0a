"""The built machine in the app without a browser, each feature against the core called
directly: a design file opened and saved, the leg geometry table, radius changes on a
general geometry, the scene drawn at a perturbed machine's points, the tool frame (pose
sliders, pivot, keys, readouts, recordings, replays), trajectory CSVs checked and played,
setpoints of every source, and the tolerance study; bad input named, the state kept."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from browser import wait_for
from scenes import ball_centres, rod_ends
from support import DEFAULT, perturbed

from app.text import plain
from app.views import tolerance as tolerance_view
from app.views.construction import RESET_NOTE, ConstructionView
from app.views.file import FileView
from app.views.geometry import MAX_BYTES, GeometryView
from app.views.pose import PoseView
from app.views.readouts import ReadoutsView
from app.views.replay import ReplayView
from app.views.scene import BODIES, RODS, SceneView
from app.views.tolerance import ToleranceView, shares_by_kind
from app.views.tool import ToolView
from app.views.trajectory import MAX_LINES, TrajectoryView
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.analysis.tolerance import tolerance_study, tolerance_vector
from hybridpm.analysis.trajectory_check import check_trajectory
from hybridpm.io.designfile import design_to_dict, format_design, parse_design
from hybridpm.io.ikd import parse_ikd
from hybridpm.io.trajectorycsv import (
    format_setpoints,
    format_trajectory_csv,
    parse_trajectory_csv,
)
from hybridpm.kinematics.setpoints import setpoints
from hybridpm.kinematics.trajectory import from_samples
from hybridpm.model import meshes
from hybridpm.model.legs import ACTUATOR_LEGS, MOTOR_LEGS
from hybridpm.model.pose import platform_anchors
from hybridpm.model.toolframe import (
    ToolFrame,
    commands_from_platform,
    pivot_position,
    platform_from_commands,
)

MACHINE = perturbed(DEFAULT, 3)
#: How closely a drawn point can match (mm): viser holds positions and vertices as float32.
DRAWN = 1e-3


def typed(session, handle, value) -> None:
    handle.value = value
    session.binder.settle(handle)


def table_cells(markdown: str) -> list[list[str]]:
    """The body rows of a markdown table, cell by cell."""
    rows = [line for line in markdown.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in row.strip("|").split("|")] for row in rows[1:]]


def test_a_design_file_round_trips_shows_its_geometry_and_bad_ones_are_refused(session, recorded):
    state, view = session.state, session.view(GeometryView)
    construction = session.view(ConstructionView)
    assert "thesis design" in view.table.content
    assert not construction.keep_geometry.visible
    name = "<b>{calibrated}</b>.json"
    assert view.open_file(name, format_design(MACHINE).encode())
    assert state.design == MACHINE
    assert plain(name) in view.info.content
    assert construction.keep_geometry.visible and construction.geometry_note.visible
    assert [b.value for b in construction.boxes.values()] == [1000.0, 1500.0, 2000.0]
    # The table, read back cell by cell, is the design's arrays (to its printed digits).
    cells = table_cells(view.table.content)
    assert [row[0] for row in cells] == ["1", "2", "3", "4", "5", "6"]

    def column(k):
        return np.array([[float(v) for v in row[k].split(",")] for row in cells])

    np.testing.assert_allclose(column(2), MACHINE.base_points, atol=5e-4)
    np.testing.assert_allclose(column(3), MACHINE.platform_points, atol=5e-4)
    np.testing.assert_allclose(column(4), MACHINE.derived.joint_axes, atol=5e-7)
    offsets = np.array(MACHINE.geometry.actuator_offsets)
    shown = np.array([float(row[5].split()[0]) for row in cells])
    np.testing.assert_allclose(shown[ACTUATOR_LEGS[:3]], np.degrees(offsets[:3]), atol=5e-5)
    np.testing.assert_allclose(shown[ACTUATOR_LEGS[3:]], offsets[3:], atol=5e-5)
    assert [row[1] for row in cells] == [
        "Motor 1",
        "Piston 1",
        "Motor 2",
        "Piston 2",
        "Motor 3",
        "Piston 3",
    ]
    # Saved, the file reads back to the same design; opened again it changes nothing.
    view.save_button.value = True
    saved_name, data = recorded.downloads[-1]
    assert saved_name == "design.json" and parse_design(data.decode()) == MACHINE
    assert view.open_file("design.json", data) and state.design == MACHINE
    assert state.log[-1].endswith("with its own leg geometry")
    bad_design_files_name_the_field_and_keep_the_construction(session, recorded)
    radius_changes_reset_the_leg_geometry_unless_it_is_kept(session)


BAD_DESIGNS = [
    (b'{"inner_radius": 1000,', "not valid JSON"),
    (b"\xff{}", "not UTF-8 text"),
    (json.dumps({"outer_radius": 1500}).encode(), "missing field 'inner_radius'"),
    (json.dumps({**design_to_dict(DEFAULT), "radius": 3}).encode(), "unknown field 'radius'"),
    (
        json.dumps({**design_to_dict(DEFAULT), "base_points": [[0, 0, 0]] * 5}).encode(),
        "base_points must be a list of 6 x 3 numbers",
    ),
    (
        json.dumps({**design_to_dict(DEFAULT), "joint_axes": [[0, 0, 0]] * 6}).encode(),
        "joint_axes must be non-zero directions",
    ),
    (json.dumps({**design_to_dict(DEFAULT), "outer_radius": 900}).encode(), "outer_radius (900)"),
    (b" " * (MAX_BYTES + 1), "1.0 MB, more than the 1 MB accepted"),
]


def bad_design_files_name_the_field_and_keep_the_construction(session, recorded):
    """Every bad file is refused with its field named; the construction stays."""
    state, view = session.state, session.view(GeometryView)
    assert view.open_file("good.json", format_design(MACHINE).encode())
    table = view.table.content
    for content, field in BAD_DESIGNS:
        assert not view.open_file("bad.json", content), field
        title, text, color = recorded.notices[-1]
        assert (title, color) == ("Invalid design file", "red"), field
        assert text.startswith("bad.json: ") and field in text, (field, text)
        assert text.endswith("the construction is kept")
        assert state.design == MACHINE and view.table.content == table


def radius_changes_reset_the_leg_geometry_unless_it_is_kept(session):
    """A radius change on a general geometry resets it (said), or keeps it when ticked."""
    state = session.state
    construction, view = session.view(ConstructionView), session.view(GeometryView)
    view.open_file("machine.json", format_design(MACHINE).encode())
    # The stroke leaves the geometry alone.
    typed(session, construction.boxes["stroke"], 2100.0)
    assert state.design.geometry == MACHINE.geometry and state.design.stroke == 2100.0
    # Unticked, a radius change gives the thesis design of the new radii, and says so.
    typed(session, construction.boxes["inner_radius"], 1100.0)
    assert state.design.is_nominal and state.design.inner_radius == 1100.0
    np.testing.assert_allclose(state.design.base_points[0], [0.0, 1100.0, 0.0], atol=1e-9)
    assert construction.message.content == RESET_NOTE
    assert state.log[-1].endswith("the leg geometry was reset to the thesis design of the radii")
    assert "thesis design" in view.table.content and not construction.keep_geometry.visible
    assert "Changed since" in view.info.content
    # Ticked, the geometry's points stay where they are.
    view.open_file("machine.json", format_design(MACHINE).encode())
    construction.keep_geometry.value = True
    typed(session, construction.boxes["outer_radius"], 1600.0)
    assert state.design.outer_radius == 1600.0 and state.design.geometry == MACHINE.geometry
    np.testing.assert_array_equal(state.design.base_points, MACHINE.base_points)
    assert construction.message.content == ""


def test_the_scene_draws_a_perturbed_machine_at_its_points_and_the_tool_frame_works(session):
    state, mechanism = session.state, session.view(SceneView).mechanism
    state.set_design(MACHINE)
    pose = np.array([40.0, -30.0, 1950.0, 0.04, -0.03, 0.1])
    state.set_pose(pose)
    B = MACHINE.base_points
    A = platform_anchors(MACHINE.platform_points, pose)
    legs = mechanism.legs
    np.testing.assert_allclose(legs.batched_positions[BODIES], B, rtol=1e-6)
    np.testing.assert_allclose(ball_centres(mechanism), A, atol=DRAWN)
    np.testing.assert_allclose(rod_ends(legs), A, atol=DRAWN)
    starts = legs.batched_positions[RODS]
    legs = (A - B) / np.linalg.norm(A - B, axis=1)[:, None]
    np.testing.assert_allclose(np.cross(starts - B, legs), 0.0, atol=DRAWN)  # on the leg
    # The U-joint blocks are centred on B_v; each motor body lies on its own first U-joint
    # axis (not the radial one), ending at the block.
    s = meshes.sizes(MACHINE)
    j = s["joint"]
    vertices = np.asarray(mechanism.joints.vertices)
    for v in range(6):
        corners = B[v] + j * np.array(
            [[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]
        )
        gaps = np.linalg.norm(vertices[None] - corners[:, None], axis=2).min(axis=1)
        np.testing.assert_allclose(gaps, 0.0, atol=DRAWN)
    for v in MOTOR_LEGS:
        u = MACHINE.derived.joint_axes[v]
        rel = vertices - B[v]
        along = rel @ u
        radial = np.linalg.norm(rel - along[:, None] * u, axis=1)
        rim = np.abs(radial - 0.8 * j) < DRAWN
        assert rim.sum() >= 48
        np.testing.assert_allclose([along[rim].min(), along[rim].max()], [-5 * j, -j], atol=DRAWN)
    # The plate lies on the plane of the outer anchors, a corner near each of them; the base
    # plate stays under every U-joint block.
    plate = np.asarray(mechanism.plate.vertices)
    outer = MACHINE.platform_points[1::2]
    normal = np.cross(outer[1] - outer[0], outer[2] - outer[0])
    normal /= np.linalg.norm(normal)
    height = (plate - outer[0]) @ normal
    assert height.min() > -DRAWN and height.max() < s["plate"] + s["ball"]
    for p in outer:
        assert np.linalg.norm(plate - p, axis=1).min() < 2 * s["ball"]
    base = np.asarray(mechanism.base.vertices)
    assert base[:, 2].max() <= (B[:, 2] - j).min() + DRAWN
    tool_sliders_set_the_platform_pose_and_rotations_keep_the_pivot(session)
    without_a_tool_a_command_is_the_platform_pose(session)


def tool_sliders_set_the_platform_pose_and_rotations_keep_the_pivot(session):
    """The Tool tab's frame: sliders are commands, the pivot stays, readouts and scene."""
    state = session.state
    tool_view, pose_view = session.view(ToolView), session.view(PoseView)
    readouts, mechanism = session.view(ReadoutsView), session.view(SceneView).mechanism
    state.set_design(MACHINE)
    state.reset_position()
    assert state.tool is None and not readouts.tool_line.visible and not mechanism.tool.visible
    typed(session, tool_view.boxes["tcp"], (30.0, -20.0, 150.0))
    typed(session, tool_view.boxes["orientation"], (5.0, -3.0, 10.0))
    typed(session, tool_view.boxes["pivot"], (10.0, 20.0, 40.0))
    tool = ToolFrame.from_display([30.0, -20.0, 150.0, 5.0, -3.0, 10.0], [10.0, 20.0, 40.0])
    assert state.tool == tool
    # The platform stayed; the sliders now show its command.
    np.testing.assert_allclose(state.pose, MACHINE.reset_pose)
    command = commands_from_platform(tool, state.pose)
    shown = [s.value for s in pose_view.sliders]
    np.testing.assert_allclose(shown[:3], command[:3], atol=1e-9)
    np.testing.assert_allclose(np.radians(shown[3:]), command[3:], atol=1e-12)
    assert pose_view.tool_note.visible and readouts.tool_line.visible
    # Moving a slider sets the platform pose of the command.
    for slider, value in zip(pose_view.sliders, (80.0, -40.0, 2100.0, 2.0, 1.0, -5.0), strict=True):
        slider.value = value
    command = np.array([80.0, -40.0, 2100.0, *np.radians([2.0, 1.0, -5.0])])
    np.testing.assert_allclose(state.pose, platform_from_commands(tool, command), atol=1e-9)
    pivot = pivot_position(tool, state.pose)
    np.testing.assert_allclose(pivot, command[:3] + np.array(tool.pivot), atol=1e-9)
    # Turning about the pivot with the sliders keeps it where it is.
    for k, angle in ((3, 8.0), (4, -6.0), (5, 25.0), (3, -12.0)):
        pose_view.sliders[k].value = angle
        np.testing.assert_allclose(pivot_position(tool, state.pose), pivot, atol=1e-9)
    # So do the arrow keys: they nudge the command too.
    state.keys.nudge(np.array([0, 0, 0, 2, -1, 3]))
    np.testing.assert_allclose(pivot_position(tool, state.pose), pivot, atol=1e-9)
    assert f"{pivot[0]:.2f}, {pivot[1]:.2f}, {pivot[2]:.2f} mm" in readouts.tool_line.content
    np.testing.assert_allclose(mechanism.tool.position, tool.tcp)
    np.testing.assert_allclose(mechanism.pivot.position, tool.pivot)
    assert mechanism.tool.visible and mechanism.pivot.visible
    # A bad value is refused and the tool kept; clearing it makes the sliders the platform's.
    typed(session, tool_view.boxes["pivot"], (float("nan"), 0.0, 0.0))
    assert state.tool == tool and tool_view.boxes["pivot"].value == (10.0, 20.0, 40.0)
    assert "Invalid tool" in state.log[-1]
    tool_view.clear_button.value = True
    assert state.tool is None and not mechanism.tool.visible and not readouts.tool_line.visible
    assert tool_view.boxes["tcp"].value == (0.0, 0.0, 0.0)
    np.testing.assert_allclose([s.value for s in pose_view.sliders[:3]], state.pose[:3])


def without_a_tool_a_command_is_the_platform_pose(session):
    """The default: commands are platform poses; an all-zero frame is no tool."""
    state = session.state
    pose = np.array([10.0, 20.0, 1900.0, 0.01, 0.02, 0.03])
    state.set_command(pose)
    np.testing.assert_array_equal(state.pose, pose)
    np.testing.assert_array_equal(state.command, pose)
    state.set_tool(ToolFrame())  # all zero: no tool
    assert state.tool is None


def test_a_recording_in_a_tool_frame_replays_to_the_same_platform_poses(session, recorded):
    state, pose_view = session.state, session.view(PoseView)
    file_view, replay_view = session.view(FileView), session.view(ReplayView)
    state.set_design(MACHINE)
    tool = ToolFrame.from_display([0.0, 50.0, 300.0, 0.0, 10.0, 0.0], [0.0, 0.0, 100.0])
    state.set_tool(tool)
    file_view.sample_toggle.value = True
    commands = []
    for k in range(4):
        pose_view.sliders[0].value = 20.0 * k
        pose_view.sliders[5].value = 4.0 * k
        commands.append(state.command.copy())
    file_view.sample_toggle.value = False
    platform = state.recording.poses
    np.testing.assert_allclose(
        platform_from_commands(tool, np.array(commands))[-1], platform[-1], atol=1e-9
    )
    file_view.save_button.value = True
    data = recorded.downloads[-1][1]
    parsed = parse_ikd(data.decode())
    assert parsed.tool == tool and parsed.full_design == MACHINE
    np.testing.assert_allclose(parsed.poses, commands_from_platform(tool, platform), atol=1e-9)
    # Opened in a session with another construction and no tool, both come back with it.
    state.set_tool(None)
    state.set_design(DEFAULT)
    assert replay_view.load("tool run.ikd", data)
    assert state.design == MACHINE and state.tool == tool
    np.testing.assert_allclose(state.replay.poses, platform, atol=1e-9)
    np.testing.assert_allclose(state.pose, platform[0], atol=1e-9)
    assert "tool frame was applied" in replay_view.info.content
    assert "with its own leg geometry" in replay_view.info.content
    state.seek(state.replay.duration)
    np.testing.assert_allclose(state.pose, platform[-1], atol=1e-9)
    np.testing.assert_allclose(state.command, commands[-1], atol=1e-9)


# ---------------------------------------------------------------- trajectories and setpoints
def ramp(n=41, top=3400.0):
    """A trajectory CSV rising from the reset height to ``top`` (out of the piston range at
    3000 mm) while turning: the file's bytes and its times (n,) and poses (n, 6) as the core
    reads them."""
    times = np.linspace(0.0, 2.0, n)
    poses = np.zeros((n, 6))
    poses[:, 0] = 100.0 * np.sin(times)
    poses[:, 2] = np.linspace(2000.0, top, n)
    poses[:, 5] = np.radians(10.0) * times
    data = format_trajectory_csv(times, poses).encode()
    return (*parse_trajectory_csv(data.decode()), data)


def wait(job) -> None:
    wait_for(lambda: not job.busy, timeout=30, what="the job")


def test_an_imported_trajectory_is_checked_as_the_core_checks_it_and_plays(session, recorded):
    state, view = session.state, session.view(TrajectoryView)
    times, poses, data = ramp()
    view.open_file("ramp.csv", data)
    wait(view.job)
    core = check_trajectory(DEFAULT, times, poses)
    got = view.imported.check
    assert not core.ok and (got.first_bad, got.time, got.reasons) == (
        core.first_bad,
        core.time,
        core.reasons,
    )
    assert f"Check failed** at sample {core.first_bad + 1} of 41" in view.status.content
    assert f"t = {core.time:.6g} s" in view.status.content
    # With a tool, the file's poses are its commands: checked again at once.
    tool = ToolFrame.from_display([0.0, 0.0, 200.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    state.set_tool(tool)
    wait(view.job)
    core = check_trajectory(DEFAULT, times, platform_from_commands(tool, poses))
    assert view.imported.tool == tool and view.imported.check.first_bad == core.first_bad
    # A bad file names its line and keeps the trajectory.
    imported = view.imported
    for content, where in (
        (
            b"time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg\n0,0,0,0,0,0\n",
            "line 1: missing column 'yaw'",
        ),
        (data.replace(b"\n0.05,", b"\n0.05x,", 1), "line 3: column 1 is not a number"),
        (
            b"time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg\n"
            b"1,0,0,2000,0,0,0\n0,0,0,2000,0,0,0\n",
            "line 3: time 0 s is before",
        ),
        (b"\xff", "line 1: not UTF-8 text"),
        (b"\n" * (MAX_LINES + 1), f"{MAX_LINES + 2:,} lines; the app reads at most"),
    ):
        view.open_file("bad.csv", content)
        wait(view.job)
        title, text, color = recorded.notices[-1]
        assert (title, color) == ("Invalid trajectory file", "red")
        assert text.startswith(f"bad.csv: {where}"), text
        assert text.endswith("the previous trajectory is kept")
        assert view.imported is imported
    # A good one passes, and plays on the mechanism as a replay of its platform poses.
    times, poses, data = ramp(top=2300.0)
    view.open_file("good.csv", data)
    wait(view.job)
    assert view.imported.check.ok and "**Check passed**" in view.status.content
    assert view.play()
    assert state.replay.name == "good.csv" and state.replay_playing
    np.testing.assert_allclose(state.replay.poses, platform_from_commands(tool, poses), atol=1e-9)
    assert "good\\.csv" in session.view(ReplayView).info.content
    state.pause()


def test_setpoints_of_every_source_are_the_cores(session, recorded):
    state, view = session.state, session.view(TrajectoryView)
    times, poses, csv = ramp(top=2300.0)
    view.open_file("path one.csv", csv)
    wait(view.job)

    def exported(source, rate, velocities=False):
        view.source.value, view.rate.value, view.velocities.value = source, rate, velocities
        count = len(recorded.downloads)
        assert view.export()
        wait(view.export_job)
        assert len(recorded.downloads) == count + 1, view.export_status.content
        return recorded.downloads[-1]

    name, data = exported("Imported trajectory", 50.0, velocities=True)
    sp = setpoints(DEFAULT, from_samples(times, poses), 50.0)
    assert name == "path_one-setpoints.csv"
    assert data.decode() == format_setpoints(sp.times, sp.positions, sp.velocities)
    # The recording in a tool frame: its commands, interpolated in that frame.
    tool = ToolFrame.from_display([10.0, 0.0, 150.0, 0.0, 5.0, 0.0], [0.0, 0.0, 50.0])
    state.set_tool(tool)
    state.start_sampling()
    for k in range(6):
        state.set_command([10.0 * k, 0.0, 2100.0, 0.0, 0.0, math.radians(2.0 * k)])
    state.stop_sampling()
    name, data = exported("Recording", 20.0)
    rec = state.recording
    commands = commands_from_platform(tool, rec.poses)
    sp = setpoints(DEFAULT, from_samples(rec.times, commands), 20.0, tool)
    assert name == "recording-setpoints.csv"
    assert data.decode() == format_setpoints(sp.times, sp.positions)
    # The replay file, in its own tool frame.
    session.view(ReplayView).load("rec.ikd", state.ikd_bytes())
    name, data = exported("Replay file", 20.0)
    file = state.replay.data
    sp = setpoints(DEFAULT, from_samples(file.times - file.times[0], file.poses), 20.0, file.tool)
    assert data.decode() == format_setpoints(sp.times, sp.positions)
    # Setpoints that fail their check are not downloaded unless asked for.
    state.set_tool(None)
    times, poses, data = ramp()
    view.open_file("high.csv", data)
    wait(view.job)
    view.source.value = "Imported trajectory"
    count = len(recorded.downloads)
    assert view.export()
    wait(view.export_job)
    assert len(recorded.downloads) == count and "fail their check" in view.export_status.content
    view.anyway.value = True
    exported("Imported trajectory", 20.0)
    # Bad inputs are named.
    view.rate.value = 0.0
    assert not view.export() and "Rate must be a positive number" in state.log[-1]
    view.rate.value = 1e7
    assert not view.export() and "the app makes at most 1,000,000" in state.log[-1]


# ---------------------------------------------------------------- tolerances
def test_the_tolerance_study_is_the_cores_on_the_same_samples_and_refuses_bad_inputs(session):
    state, view = session.state, session.view(ToleranceView)
    state.set_design(MACHINE)
    pose = np.array([50.0, -30.0, 1900.0, 0.05, 0.0, 0.1])
    state.set_pose(pose)
    for key, value in (("base", 0.05), ("platform", 0.04), ("motor_offset", 0.01)):
        view.tolerances[key].value = value
    view.tolerances["piston_offset"].value = 0.0
    view.samples.value, view.distribution.value, view.seed.value = 2048, "uniform", 3
    view.box.size.value, view.box.points.value = 100.0, 3
    assert view.run()
    wait(view.job)
    # The task: a 3 x 3 x 3 grid 50 mm either side of the position, at its orientation.
    grid = np.array([[a, b, c] for a in (-50, 0, 50) for b in (-50, 0, 50) for c in (-50, 0, 50)])
    task = np.tile(pose, (27, 1))
    task[:, :3] += grid
    params = GeometryParameters(MACHINE)
    tolerances = tolerance_vector(params, base=0.05, platform=0.04, motor_offset=math.radians(0.01))
    core = tolerance_study(MACHINE, task, tolerances, 2048, distribution="uniform", seed=3)
    result = view.result
    for name in ("position_pct", "orientation_pct", "position_worst", "orientation_worst"):
        np.testing.assert_allclose(getattr(result, name), getattr(core, name), rtol=1e-5)
    assert [s["name"] for s in result.sensitivities] == [s["name"] for s in core.sensitivities]
    np.testing.assert_allclose(
        [s["position_share"] for s in result.sensitivities],
        [s["position_share"] for s in core.sensitivities],
        rtol=1e-9,
        atol=1e-15,
    )
    text = view.results.content
    assert f"position {core.position_pct:.4g} mm" in text
    assert f"orientation {math.degrees(core.orientation_worst):.4g}°" in text
    kinds = {k: p for k, p, _ in shares_by_kind(result)}
    assert set(kinds) == {"Base points", "Platform anchors", "Motor offsets"}
    assert max(kinds, key=kinds.get) == "Motor offsets"  # 0.01 deg on the zeros matters most
    assert sum(kinds.values()) == pytest.approx(1.0)
    refused_studies_keep_the_previous_results(session)
    # With a tool, the errors are those of its tool centre point, over the recording.
    tool = ToolFrame.from_display([0.0, 0.0, 400.0, 0.0, 0.0, 0.0], None)
    state.set_tool(tool)
    state.start_sampling()
    for k in range(5):
        state.set_pose(pose + [10.0 * k, 0.0, 0.0, 0.0, 0.0, 0.01 * k])
    state.stop_sampling()
    view.task.value = "Recording"
    assert view.run()
    wait(view.job)
    core = tolerance_study(
        MACHINE, state.recording.poses, tolerances, 2048, distribution="uniform", seed=3, tool=tool
    )
    np.testing.assert_allclose(view.result.position_pct, core.position_pct, rtol=1e-5)
    assert "at the tool centre point" in view.results.content
    assert not view.stale and "Done" in view.status.content
    # Another tool frame or construction: the result stays, said to be out of date.
    state.set_tool(None)
    assert view.stale and "Out of date" in view.status.content
    state.set_tool(tool)
    state.change_construction("stroke", 2100.0)
    assert view.stale and "Out of date" in view.status.content
    state.set_tool(None)
    # Cancelled, a study leaves the results as they were.
    result = view.result
    view.samples.value, view.box.points.value = 50_000, 10
    view.task.value = "Workspace box"
    assert view.run()
    view.cancel()
    assert not view.job.busy and view.result is result
    assert "Cancelled" in view.status.content


def refused_studies_keep_the_previous_results(session):
    """Bad inputs, an empty recording or a task out of reach: named, nothing runs."""
    state, view = session.state, session.view(ToleranceView)
    result, pose = view.result, state.pose.copy()
    shown = {key: box.value for key, box in view.tolerances.items()}
    for box in view.tolerances.values():
        box.value = 0.0
    assert not view.run() and "give at least one that is above 0" in state.log[-1]
    for key, box in view.tolerances.items():
        box.value = shown[key]
    for handle, value, why in (
        (view.tolerances["base"], -0.1, "Base points (mm) must be a finite number >= 0"),
        (view.samples, 200_000, "Samples must be a whole number in 1..100,000"),
        (view.box.points, 11, "Points per axis must be a whole number in 1..10"),
    ):
        previous = handle.value
        handle.value = value
        assert not view.run() and why in state.log[-1], state.log[-1]
        handle.value = previous
    view.task.value = "Recording"
    assert not view.run() and "the recording holds no samples" in state.log[-1]
    view.task.value = "Workspace box"
    state.set_pose([0.0, 0.0, 200.0, 0.0, 0.0, 0.0])  # far below the piston range
    assert not view.run() and "no task pose is within the limits" in state.log[-1]
    state.set_pose(pose)
    assert view.result is result


def test_a_large_tolerance_study_runs_on_the_shared_engine_with_the_same_result(
    session, shared, monkeypatch
):
    state, view = session.state, session.view(ToleranceView)
    view.tolerances["base"].value, view.tolerances["piston_offset"].value = 0.05, 0.0
    view.samples.value, view.box.points.value = 512, 2
    assert view.run()
    wait(view.job)
    local = view.result
    assert shared.made == []  # a small study stays in this process
    monkeypatch.setattr(tolerance_view, "LARGE_PAIRS", 1)
    # Behind this turn the study waits in line: its status is read before it can finish.
    with shared.engine.turn(lambda: False):
        assert view.run() and "shared engine" in view.status.content
    wait(view.job)
    assert len(shared.made) == 1 and view.result is not local
    for name in ("position_pct", "orientation_pct", "position_worst", "orientation_worst"):
        assert getattr(view.result, name) == getattr(local, name)
    assert "Tolerance study of a 200 mm box" in state.log[-1]
