"""The built machine in the app without a browser, each feature against the core called
directly: a design file opened and saved, the leg geometry table, radius changes on a
general geometry, the scene drawn at a perturbed machine's points, the tool frame (pose
sliders, pivot, keys, readouts, recordings, replays); bad input named, the state kept."""

from __future__ import annotations

import json

import numpy as np
from scenes import ball_centres, rod_ends
from sessions import typed
from support import DEFAULT, perturbed

from app.text import plain
from app.views.construction import RESET_NOTE, ConstructionView
from app.views.file import FileView
from app.views.geometry import MAX_BYTES, GeometryView
from app.views.pose import PoseView
from app.views.readouts import ReadoutsView
from app.views.replay import ReplayView
from app.views.scene import BODIES, RODS, SceneView
from app.views.tool import ToolView
from hybridpm.io.designfile import design_to_dict, format_design, parse_design
from hybridpm.io.ikd import parse_ikd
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
