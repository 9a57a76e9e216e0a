"""The views of the Analyse and Design modes without a browser: Dynamics, Synthesis and the
Workspace tab (workspace, accuracy, yaw range, the thesis's figures), compared with the core
called here and with routes of their own (binary erosion for the boundary nodes, finite
differences of the inverse kinematics for the error covariance, the closed form of the home
orientation)."""

from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np
import pytest
from browser import wait_for
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage
from support import DEFAULT, reachable_poses
from viser.transforms import SO3

from app.views.accuracy import ELLIPSOID_SIZE, AccuracyView
from app.views.construction import ConstructionView
from app.views.dynamics import MAX_SAMPLES, DynamicsView
from app.views.figures import PLOT_SAMPLES, FiguresView
from app.views.file import FileView
from app.views.pose import PoseView
from app.views.shapes import boundary_surface, exaggeration
from app.views.synthesis import MAX_LISTED, SynthesisView
from app.views.workspace import MM3_PER_M3, YAW_STEPS, WorkspaceView, YawRangeView
from hybridpm import inverse_kinematics, reachability
from hybridpm.analysis.accuracy import error_ellipsoid
from hybridpm.analysis.limits import check_limits
from hybridpm.analysis.orientation import yaw_range
from hybridpm.analysis.workspace import constant_orientation_workspace
from hybridpm.dynamics import MassProperties, inverse_dynamics
from hybridpm.kinematics.trajectory import circle, from_samples, hold, quintic, sine
from hybridpm.synthesis.cassom import PLATFORM_SHAPES, enumerate_structures, synthesize, violations

#: The lowest resolution offered: the fastest workspace.
FAST = "24"
#: Mass inputs of the comparisons, by field of the load (kg, mm, kg m^2); see core_massprops.
MASS_INPUTS = {
    "platform_mass": 80.0,
    "payload_mass": 5.0,
    "payload_offset": (10.0, -20.0, 50.0),
    "motor_inertia": 0.2,
    "rod_mass": 3.0,
}
POSE = np.array([100.0, -50.0, 1900.0, math.radians(2.0), math.radians(-1.0), math.radians(5.0)])


def core_massprops(platform=80.0, payload=5.0, offset=(10.0, -20.0, 50.0), inertia=0.2, rod=3.0):
    """The mass properties the view should build, from the core directly (SI units)."""
    return MassProperties.uniform(
        platform,
        DEFAULT.outer_radius / 1000.0,
        payload=payload,
        payload_com=np.array(offset) / 1000.0,
        motor_inertia=inertia,
        rod_mass=rod,
    )


def typed(session, handle, value) -> None:
    """A value typed into a box, applied once the typing pauses."""
    handle.value = value
    session.binder.settle(handle)


def set_mass(session, **values) -> None:
    panel = session.view(DynamicsView)
    for field, value in {**MASS_INPUTS, **values}.items():
        typed(session, panel.mass_handles[field], value)


def last_log(session) -> str:
    return session.state.log[-1]


def compute_dynamics(panel) -> bool:
    """Press Compute and wait for the result; True when it was computed."""
    before = panel.result
    panel.compute()
    wait_for(lambda: not panel.job.busy, timeout=60, what="the dynamics")
    return panel.result is not before


# ------------------------------------------------------------------ dynamics


def test_bad_mass_inputs_are_rejected_with_the_core_message(session):
    panel = session.view(DynamicsView)
    set_mass(session)
    for field, bad, call in [
        ("platform_mass", -5.0, lambda: core_massprops(platform=-5.0)),
        ("payload_mass", -1.0, lambda: core_massprops(payload=-1.0)),
        ("motor_inertia", -0.5, lambda: core_massprops(inertia=-0.5)),
        ("rod_mass", float("inf"), lambda: core_massprops(rod=float("inf"))),
        ("payload_offset", (float("nan"), 0.0, 0.0), lambda: core_massprops(offset=(np.nan, 0, 0))),
    ]:
        with pytest.raises(ValueError) as core:
            call()
        typed(session, panel.mass_handles[field], bad)
        assert str(core.value) in last_log(session)
        assert "the previous value" in last_log(session)
        assert panel.mass_handles[field].value == MASS_INPUTS[field]
        assert getattr(session.state.load, field) == MASS_INPUTS[field]
    # A good value is taken.
    typed(session, panel.mass_handles["payload_mass"], 40.0)
    assert session.state.massprops.moving.mass == pytest.approx(80.0 + 40.0)


def _set_motion(panel, kind: str, **params) -> None:
    panel.motion.value = kind
    for name, value in params.items():
        panel.params[name].value = value


CASES = {
    "Quintic to target": (
        {"target_position": (-200.0, 150.0, 2100.0), "target_angles": (3.0, 0.0, -10.0)},
        lambda n: quintic(POSE, [-200, 150, 2100, *np.radians([3.0, 0.0, -10.0])], 1.5, n),
    ),
    "Circle": (
        {"radius": 250.0, "period": 3.0, "turns": 1.5},
        lambda n: circle(POSE, 250.0, 3.0, n, 1.5),
    ),
    "Sine": (
        {"coordinate": "roll", "amplitude": 6.0, "frequency": 0.8},
        lambda n: sine(POSE, "roll", math.radians(6.0), 0.8, 1.5, n),
    ),
    "Hold": ({}, lambda n: hold(POSE, 1.5, n)),
}


@pytest.mark.parametrize("kind", list(CASES))
def test_compute_plots_the_efforts_of_each_motion(session, kind):
    panel = session.view(DynamicsView)
    set_mass(session)
    session.state.set_pose(POSE)
    params, make = CASES[kind]
    _set_motion(panel, kind, duration=1.5, samples=121, **params)
    assert compute_dynamics(panel)
    expected = inverse_dynamics(DEFAULT, core_massprops(), make(121))
    t, *torques = panel.torque_plot.data
    _, *forces = panel.force_plot.data
    np.testing.assert_allclose(t, expected.times)
    np.testing.assert_allclose(np.array(torques).T, expected.torques, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(np.array(forces).T, expected.forces, rtol=1e-10, atol=1e-9)
    assert panel.torque_plot.visible and panel.force_plot.visible
    for k, peak in enumerate(expected.peak_efforts):
        unit = "N m" if k < 3 else "N"
        assert f"| {peak:.4g} {unit} |" in panel.peaks.content
    assert panel.message.content.startswith(f"**Computed** ({kind}): 121 samples")
    # Only the parameters of the chosen motion are on show.
    assert panel.params["samples"].visible
    assert panel.params["radius"].visible == (kind == "Circle")
    assert panel.params["target_position"].visible == (kind == "Quintic to target")


def test_compute_the_recorded_samples(session):
    panel = session.view(DynamicsView)
    set_mass(session)
    session.state.clear_recording()
    _set_motion(panel, "Recording", samples=60)
    previous = panel.result
    assert not compute_dynamics(panel)
    assert "the recording holds 0 sample(s)" in panel.message.content
    assert panel.result is previous
    session.view(FileView).sample_toggle.value = True
    for x, yaw in [(0.0, 0.0), (80.0, 4.0), (150.0, 6.0), (190.0, 9.0)]:
        session.view(PoseView).sliders[0].value = x
        session.view(PoseView).sliders[5].value = yaw
    session.view(FileView).sample_toggle.value = False
    rows = session.state.recording.rows()
    assert compute_dynamics(panel)
    poses = rows[:, 1:7].copy()
    poses[:, 3:] = np.radians(poses[:, 3:])
    expected = inverse_dynamics(DEFAULT, core_massprops(), from_samples(rows[:, 0], poses, 60))
    np.testing.assert_allclose(panel.force_plot.data[0], expected.times)
    np.testing.assert_allclose(panel.result.efforts, expected.efforts, rtol=1e-10, atol=1e-9)


def test_bad_motion_parameters_keep_the_previous_results(session):
    panel = session.view(DynamicsView)
    set_mass(session)
    session.state.set_pose(POSE)
    _set_motion(panel, "Hold", duration=1.0, samples=11)
    assert compute_dynamics(panel)
    shown = panel.result
    for kind, params, call in [
        ("Circle", {"radius": -5.0}, lambda: circle(POSE, -5.0, 3.0)),
        ("Sine", {"frequency": 0.0}, lambda: sine(POSE, "z", 1.0, 0.0, 1.0)),
        ("Hold", {"duration": -1.0}, lambda: hold(POSE, -1.0)),
        ("Hold", {"duration": 1.0, "samples": 1}, lambda: hold(POSE, 1.0, 1)),
    ]:
        with pytest.raises(ValueError) as core:
            call()
        _set_motion(panel, kind, **params)
        assert not compute_dynamics(panel)
        assert str(core.value) in panel.message.content
        assert str(core.value) in last_log(session)
        assert panel.result is shown
    _set_motion(panel, "Hold", samples=MAX_SAMPLES + 1)
    assert not compute_dynamics(panel)
    assert f"at most {MAX_SAMPLES:,}" in panel.message.content
    _set_motion(panel, "Circle", radius=300.0, period=4.0, samples=201)


def test_out_of_limits_near_singular_and_singular_motions(session):
    panel = session.view(DynamicsView)
    set_mass(session)
    session.state.reset_position()
    # Above the pistons' maximum: computed, with the limits of the first sample beyond.
    _set_motion(
        panel,
        "Quintic to target",
        target_position=(0.0, 0.0, 3500.0),
        target_angles=(0.0, 0.0, 0.0),
        duration=2.0,
        samples=101,
    )
    assert compute_dynamics(panel)
    traj = quintic(DEFAULT.reset_pose, [0, 0, 3500, 0, 0, 0], 2.0, 101)
    reach = reachability(DEFAULT, traj.poses)
    first = int(np.flatnonzero(~reach.ok)[0])
    assert f"{(~reach.ok).sum()} samples outside the limits" in panel.message.content
    assert f"first at t = {traj.times[first]:.4g} s" in panel.message.content
    assert "; ".join(reach.reasons(first)) in panel.message.content
    assert "Piston 1" in reach.reasons(first)[0]
    # Down to 1 mm above the base: the legs nearly lie in the base plane.
    panel.params["target_position"].value = (0.0, 0.0, 1.0)
    assert compute_dynamics(panel)
    assert "near a singularity at t = 2 s" in panel.message.content
    computed = panel.result
    # Onto the base itself: no finite efforts, the previous results stay.
    panel.params["target_position"].value = (0.0, 0.0, 0.0)
    assert not compute_dynamics(panel)
    assert "passes a singular pose at t = 2 s" in panel.message.content
    assert panel.result is computed


# ----------------------------------------------------------------- synthesis


def set_synthesis(session, lambda_, dof, counts) -> None:
    """Set the inputs; non-zero counts first, so no step leaves every count at zero."""
    panel = session.view(SynthesisView)
    typed(session, panel.inputs["lambda_"], lambda_)
    typed(session, panel.inputs["dof"], dof)
    order = sorted(PLATFORM_SHAPES, key=lambda k: counts[k] == 0)
    for name in order:
        typed(session, panel.inputs[name], counts[name])


def test_synthesis_starts_at_the_worked_example_of_section_3_2(session):
    panel = session.view(SynthesisView)
    set_synthesis(
        session, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2}
    )
    s = panel.structure
    # The thesis's numbers: N = 16, C = 5, b = 11, L = 8, j = 48, j_b = 4 with 4 extra.
    assert (s.platform_joints, s.connections, s.branches, s.loops, s.joints) == (16, 5, 11, 8, 48)
    assert (s.joints_per_branch, s.extra_joints, s.vacant_branches) == (4, 4, 6)
    text = panel.result.content
    for row in [
        "| connections C | 5 |",
        "| branches b | 11 |",
        "| vacant branches b_v | 6 |",
        "| loops L | 8 |",
        "| joints j | 48 |",
        "| links n | 40 |",
        "| branch split | 4 with 5 joints, 7 with 4 joints |",
    ]:
        assert row in text
    assert "class 3, type 4-6-6, kind 5, order 6" in text
    assert "hybridpm synth --lambda 6 --dof 6 --quadrilaterals 1 --hexagons 2" in (
        panel.command.content
    )


@settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    lambda_=st.integers(2, 6),
    dof=st.integers(0, 8),
    counts=st.lists(st.integers(0, 3), min_size=4, max_size=4).filter(any),
)
def test_synthesis_shows_the_core_structure_or_its_broken_conditions(session, lambda_, dof, counts):
    panel = session.view(SynthesisView)
    named = dict(zip(PLATFORM_SHAPES, counts, strict=True))
    set_synthesis(session, lambda_, dof, named)
    B = sum(counts)
    N = int(np.dot(counts, [3, 4, 5, 6]))
    problems = violations(lambda_, dof, B, N)
    if problems:
        assert panel.structure is None and panel.problems == problems
        assert panel.result.content.startswith(f"**Invalid specification** (B = {B}, N = {N})")
        for p in problems:
            assert f"- {p}" in panel.result.content
    else:
        expected = synthesize(lambda_, dof, *counts)
        assert panel.structure == expected
        assert f"| joints j | {expected.joints} |" in panel.result.content
        assert f"| loops L | {expected.loops} |" in panel.result.content


def test_bad_synthesis_input_is_rejected_and_the_last_value_kept(session):
    panel = session.view(SynthesisView)
    set_synthesis(
        session, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2}
    )
    for name, bad, call in [
        ("triangles", -1, lambda: synthesize(6, 6, -1, 1, 0, 2)),
        ("lambda_", 7, lambda: synthesize(7, 6, 0, 1, 0, 2)),
        ("dof", -2, lambda: synthesize(6, -2, 0, 1, 0, 2)),
    ]:
        with pytest.raises(ValueError) as core:
            call()
        kept = panel.inputs[name].value
        typed(session, panel.inputs[name], bad)
        assert str(core.value) in last_log(session)
        assert panel.inputs[name].value == kept == panel.values[name]
    typed(session, panel.inputs["quadrilaterals"], 0)
    typed(session, panel.inputs["hexagons"], 0)  # would leave no platform at all
    assert "at least one platform is needed" in last_log(session)
    assert panel.inputs["hexagons"].value == 2 and panel.structure.platforms == 2


def test_enumeration_lists_exactly_the_valid_structures_within_a_bound(session):
    panel = session.view(SynthesisView)
    set_synthesis(
        session, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2}
    )
    panel.enumerate_toggle.value = True
    typed(session, panel.max_platforms, 3)
    expected = enumerate_structures(6, 6, 3)
    assert panel.found == expected
    rows = [line for line in panel.listing.content.splitlines() if line.startswith("| ")]
    assert len(rows) == 1 + min(len(expected), MAX_LISTED)  # the header row and the structures
    for s, row in zip(expected, rows[1:], strict=False):
        assert row.startswith(f"| {s.platforms} | {' | '.join(map(str, s.shape_counts))} |")
    assert f"**{len(expected)} valid structures** with at most 3 platforms" in panel.listing.content
    # Every listed structure satisfies every condition; the worked example is among them.
    assert all(not violations(6, 6, s.platforms, s.platform_joints) for s in panel.found)
    assert synthesize(6, 6, 0, 1, 0, 2) in panel.found
    # A wide bound is listed in part, and says so.
    typed(session, panel.max_platforms, 12)
    assert len(panel.found) == len(enumerate_structures(6, 6, 12)) > MAX_LISTED
    assert f"the first {MAX_LISTED} shown" in panel.listing.content
    # Out of the core's range: rejected with its message, the last bound kept.
    with pytest.raises(ValueError) as core:
        enumerate_structures(6, 6, 31)
    typed(session, panel.max_platforms, 31)
    assert str(core.value) in last_log(session) and panel.max_platforms.value == 12
    # Changing lambda lists its structures at once; switching off clears the list.
    typed(session, panel.inputs["lambda_"], 3)
    assert panel.found == enumerate_structures(3, 6, 12)
    panel.enumerate_toggle.value = False
    assert panel.found == [] and panel.listing.content == ""
    assert not panel.max_platforms.visible


# ------------------------------------------------------------------ workspace


def compute(panel) -> None:
    """Start a workspace computation and wait for its result."""
    assert panel.compute()
    wait_for(lambda: not panel.job.busy, timeout=60, what="the workspace")


def set_design(session, **fields) -> None:
    for field, value in fields.items():
        typed(session, session.view(ConstructionView).boxes[field], value)


def enclosed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def assert_closed_and_oriented(faces: np.ndarray) -> None:
    """Every directed edge a->b is matched by as many b->a: closed, consistently oriented."""
    edges = Counter(
        map(tuple, np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]))
    )
    assert all(edges[(b, a)] == count for (a, b), count in edges.items())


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
    wait_for(lambda: not panel.job.busy, timeout=60, what="the recomputation")
    assert panel.result.design == session.state.design and panel.result.design.stroke == 1800.0
    set_design(session, outer_radius=1600.0)
    assert panel.job.busy
    wait_for(lambda: not panel.job.busy, timeout=60, what="the recomputation")
    assert panel.result.design.outer_radius == 1600.0 and panel.stale.content == ""
    core = constant_orientation_workspace(session.state.design, session.state.pose[3:], int(FAST))
    assert panel.result.workspace.volume == core.volume
    panel.auto.value = False
    set_design(session, outer_radius=1500.0, stroke=2000.0)
    assert session.state.design == DEFAULT


def _cube_grid(n: int, lo: float = -1.0, hi: float = 1.0) -> tuple:
    h = (hi - lo) / n
    axis = lo + (np.arange(n) + 0.5) * h
    return (axis, axis, axis), np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(12, 28),
    centre=st.tuples(*[st.floats(-0.2, 0.2)] * 3),
    semi=st.tuples(*[st.floats(0.3, 0.75)] * 3),
)
def test_boundary_surface_of_an_ellipsoid_is_closed_and_encloses_its_volume(n, centre, semi):
    axes, grid = _cube_grid(n)
    inside = np.sum(((grid - centre) / semi) ** 2, axis=-1) < 1.0
    vertices, faces = boundary_surface(inside, axes)
    assert_closed_and_oriented(faces)
    h = 2.0 / n
    # Every vertex lies within a cell diagonal of the true boundary.
    radial = np.sqrt(np.sum(((vertices - centre) / semi) ** 2, axis=-1))
    assert np.all(np.abs(radial - 1.0) * min(semi) <= math.sqrt(3) * h)
    exact = 4.0 / 3.0 * math.pi * np.prod(semi)
    area = 4.0 * math.pi * max(semi) ** 2
    assert abs(enclosed_volume(vertices, faces) - exact) < 0.5 * h * area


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
    # Only the position matters: turning the platform computes nothing new.
    wait_for(lambda: not panel.job.busy, what="the yaw job to end")
    session.view(PoseView).sliders[5].value = -10.0
    assert not panel.job.busy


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
