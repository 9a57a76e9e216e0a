"""The stiffness views without a browser: the live readout above the modes, the Stiffness
tab (actuator stiffnesses, compliance ellipsoid) and the stiffness map of the Workspace
tab, against the core called here: the readout that computes its own leg geometry, K^-1 for
the ellipsoid, the core's map on the workspace's grid."""

from __future__ import annotations

import math
import re
import time
from dataclasses import replace

import numpy as np
import pytest
from sessions import typed, wait
from support import DEFAULT, first_kind_pose, random_poses
from viser.transforms import SO3

from app.views.accuracy import ELLIPSOID_SIZE
from app.views.dynamics import DynamicsView
from app.views.stiffness import (
    CLIP,
    DEFAULT_ELLIPSOID_LOAD,
    FAR,
    StiffnessReadoutView,
    StiffnessView,
    si_text,
)
from app.views.stiffness_map import STIFF_COLOR, WEAK_COLOR, StiffnessMapView
from app.views.workspace import WorkspaceView
from hybridpm.analysis.elastic import (
    DEFAULT_MOTOR_STIFFNESS,
    DEFAULT_PISTON_STIFFNESS,
    ActuatorStiffness,
    PlatformLoad,
)
from hybridpm.analysis.stiffness_views import stiffness_map, stiffness_readout
from hybridpm.dynamics import MassProperties

MM = 1e-3
#: A motor leg on its axis: roll -30 deg at z = 500 puts anchor 1 on motor 1's axis.
SECOND_KIND = np.array([0.0, 400.0, 500.0, math.radians(-30.0), 0.0, 0.0])
FAST = 24


def weight(platform: float = 100.0, payload: float = 0.0, offset=(0.0, 0.0, 0.0)):
    """The weight the readout should carry, from the core's mass model (SI)."""
    massprops = MassProperties.uniform(
        platform,
        DEFAULT.outer_radius * MM,
        payload=payload,
        payload_com=np.array(offset) * MM,
    )
    return PlatformLoad.weight(massprops)


def core_readout(pose, load, motor=DEFAULT_MOTOR_STIFFNESS, piston=DEFAULT_PISTON_STIFFNESS):
    """The core's readout, computing the leg geometry itself (not the pose state's)."""
    return stiffness_readout(DEFAULT, pose, ActuatorStiffness(motor, piston), load)


def go(session, pose) -> None:
    session.state.set_pose(pose)
    session.state.settle()


def test_the_readout_is_the_cores_and_follows_the_load_and_the_stiffnesses(session):
    above = session.view(StiffnessReadoutView)
    for pose in random_poses(DEFAULT, 4, seed=3):
        go(session, pose)
        r = session.state.stiffness_readout
        core = core_readout(pose, weight())
        assert r.min_translational == pytest.approx(core.min_translational, rel=1e-9)
        assert r.min_rotational == pytest.approx(core.min_rotational, rel=1e-9)
        np.testing.assert_allclose(r.deflection, core.deflection, rtol=1e-8, atol=1e-15)
        shown = above.text.content
        assert si_text(core.min_translational, "N/m") in shown
        assert si_text(core.min_rotational, "N m/rad") in shown
        assert si_text(float(np.linalg.norm(core.deflection[:3])), "m") in shown
        assert "under 981 N" in shown  # the default 100 kg platform
    pose = session.state.pose.copy()
    # A payload off the centre: the weight and its moment move the platform further.
    boxes = session.view(DynamicsView).mass_handles
    typed(session, boxes["payload_mass"], 300.0)
    typed(session, boxes["payload_offset"], (400.0, 0.0, 100.0))
    loaded = core_readout(pose, weight(payload=300.0, offset=(400.0, 0.0, 100.0)))
    r = session.state.stiffness_readout
    np.testing.assert_allclose(r.deflection, loaded.deflection, rtol=1e-8, atol=1e-15)
    assert r.min_translational == pytest.approx(loaded.min_translational, rel=1e-9)
    assert si_text(float(np.linalg.norm(loaded.deflection[3:])), "rad") in above.text.content
    # Softer motors: the weakest stiffness drops to theirs.
    tab = session.view(StiffnessView)
    typed(session, tab.boxes["motor"], 1e7)
    assert session.state.stiffness.motor == 1e7
    soft = core_readout(pose, weight(payload=300.0, offset=(400.0, 0.0, 100.0)), motor=1e7)
    assert session.state.stiffness_readout.min_translational == pytest.approx(
        soft.min_translational, rel=1e-9
    )
    assert soft.min_translational < 0.1 * loaded.min_translational
    assert si_text(soft.min_translational, "N/m") in above.text.content
    # No mass: no load, no deflection, the unloaded stiffness.
    typed(session, boxes["payload_mass"], 0.0)
    typed(session, boxes["platform_mass"], 0.0)
    free = core_readout(pose, None, motor=1e7)
    assert "no load" in above.text.content
    assert si_text(free.min_translational, "N/m") in above.text.content
    # The readout is computed once per pose, load and stiffnesses.
    assert session.state.stiffness_readout is session.state.stiffness_readout


def test_bad_stiffness_inputs_name_the_field_and_keep_the_previous_values(session):
    tab = session.view(StiffnessView)
    typed(session, tab.boxes["motor"], 2e8)
    typed(session, tab.boxes["piston"], 5e7)
    before = session.state.stiffness_readout
    shown = session.view(StiffnessReadoutView).text.content
    for field, bad, message in (
        ("motor", -1.0, "Motor stiffness must be a finite number > 0 N m/rad, got -1"),
        ("motor", 0.0, "Motor stiffness must be a finite number > 0 N m/rad, got 0"),
        ("piston", float("inf"), "Piston stiffness must be a finite number > 0 N/m, got inf"),
    ):
        typed(session, tab.boxes[field], bad)
        assert message in session.state.log[-1]
        assert "the previous value is kept" in session.state.log[-1]
        assert (session.state.stiffness.motor, session.state.stiffness.piston) == (2e8, 5e7)
        assert (tab.boxes["motor"].value, tab.boxes["piston"].value) == (2e8, 5e7)
        assert session.state.stiffness_readout is before
        assert session.view(StiffnessReadoutView).text.content == shown
    with pytest.raises(ValueError, match="Piston stiffness must be a number"):
        session.state.set_stiffness("piston", "stiff")
    tab.show_ellipsoid.value = True
    typed(session, tab.load_box, -5.0)
    assert "Ellipsoid load must be a finite number > 0 N, got -5" in session.state.log[-1]
    assert tab.load == DEFAULT_ELLIPSOID_LOAD == tab.load_box.value
    tab.show_ellipsoid.value = False


#: Powers of ten of the SI prefixes the texts use, for reading them back.
PREFIX_POWERS = {"G": 9, "M": 6, "k": 3, "": 0, "m": -3, "µ": -6, "n": -9}


def test_the_deflection_rows_share_the_exact_deflections_prefix_and_read_back(session):
    tab = session.view(StiffnessView)
    typed(session, session.view(DynamicsView).mass_handles["payload_mass"], 300.0)
    typed(session, session.view(DynamicsView).mass_handles["payload_offset"], (400.0, 0, 100.0))
    for pose in random_poses(DEFAULT, 3, seed=11):
        go(session, pose)
        r = session.state.stiffness_readout
        rows = {
            name: (np.array([float(c) for c in numbers.split(", ")]), prefix)
            for name, numbers, prefix in re.findall(
                r"\*\*(Deflection|linear estimate|exact - linear)\*\*: \(([^)]*)\) (\S?)m,",
                tab.principal.content,
            )
        }
        assert len(rows) == 3
        # One prefix, that of the exact deflection's largest component (its power of ten).
        largest = float(np.max(np.abs(r.deflection[:3])))
        power = 3 * math.floor(math.log10(largest) / 3)
        assert {p for _, p in rows.values()} == {p for p, k in PREFIX_POWERS.items() if k == power}
        for name, truth in (
            ("Deflection", r.deflection[:3]),
            ("linear estimate", r.deflection_linear[:3]),
            ("exact - linear", r.deflection[:3] - r.deflection_linear[:3]),
        ):
            shown, prefix = rows[name]
            unit = 10.0 ** PREFIX_POWERS[prefix]
            # Three significant digits of the largest component in that unit.
            assert np.abs(shown - truth / unit).max() <= 0.006 * largest / unit, name


def drawn_ellipsoid(tab) -> np.ndarray:
    """The drawn ellipsoid's matrix (semi-axes squared along its axes), undone by the factor."""
    turn = SO3(np.asarray(tab.drawing.frame.wxyz)).as_matrix()
    axes = np.asarray(tab.drawing.mesh.scale) / tab.factor
    return turn @ np.diag(axes**2) @ turn.T


def test_the_drawn_ellipsoid_is_the_cores_compliance_scaled_by_the_shown_factor(session):
    tab = session.view(StiffnessView)
    tab.show_ellipsoid.value = True
    typed(session, tab.load_box, 2500.0)
    target = ELLIPSOID_SIZE * DEFAULT.inner_radius
    for pose in random_poses(DEFAULT, 4, seed=8):
        go(session, pose)
        # The deflections under forces of 2.5 kN with the platform free to turn: the
        # image of that sphere under the force block of K^-1 (m/N), in mm.
        K = core_readout(pose, weight()).stiffness
        C = 2500.0 * np.linalg.inv(K)[:3, :3] / MM
        drawn = drawn_ellipsoid(tab)
        np.testing.assert_allclose(drawn, C @ C.T, rtol=1e-6, atol=1e-9 * np.abs(C @ C.T).max())
        np.testing.assert_allclose(tab.drawing.frame.position, pose[:3], atol=1e-9)
        assert tab.drawing.mesh.visible and tab.drawing.frame.visible and not tab.clipped
        assert f"drawn enlarged {tab.factor:g}×" in tab.text.content
        largest = tab.factor * float(np.max(np.asarray(tab.drawing.mesh.scale) / tab.factor))
        assert target / 2.5 < largest <= target * (1 + 1e-9)
    tab.show_ellipsoid.value = False
    assert not tab.drawing.frame.visible and tab.factor is None


def test_the_ellipsoid_is_hidden_at_a_second_kind_pose_and_clipped_near_a_first_kind_one(
    session,
):
    tab = session.view(StiffnessView)
    tab.show_ellipsoid.value = True
    go(session, DEFAULT.reset_pose)
    assert tab.drawing.mesh.visible
    go(session, SECOND_KIND)
    assert session.state.pose_state.kind == "second kind"
    assert np.isnan(core_readout(SECOND_KIND, weight()).min_translational)
    assert not tab.drawing.mesh.visible and tab.factor is None
    assert "not drawn" in tab.text.content and "second kind" in tab.text.content
    assert "second kind" in session.view(StiffnessReadoutView).text.content
    # Near a first-kind singularity one deflection grows without bound: the drawing
    # follows the others and is clipped along it.
    target = ELLIPSOID_SIZE * DEFAULT.inner_radius
    near = first_kind_pose() + [0.0, 0.0, 0.0, 0.0, 0.0, 0.02]
    go(session, near)
    axes = 1000.0 / core_readout(near, weight()).compliance.translational_stiffness / MM
    assert tab.clipped and tab.drawing.mesh.visible and "Clipped" in tab.text.content
    np.testing.assert_allclose(tab.axes[1:], axes[1:], rtol=1e-6)
    assert tab.axes[0] * tab.factor == pytest.approx(CLIP * target)
    assert axes[0] * tab.factor > CLIP * target
    assert tab.factor * axes[1] <= target * (1 + 1e-9)
    # Closer still, the weight finds no equilibrium near the pose: said, nothing drawn.
    closer = first_kind_pose() + [0.0, 0.0, 0.0, 0.0, 0.0, 1e-3]
    go(session, closer)
    moved = np.linalg.norm(core_readout(closer, weight()).deflection[:3])
    assert moved > FAR * DEFAULT.characteristic_length * MM
    assert "no equilibrium near this pose" in session.view(StiffnessReadoutView).text.content
    assert not tab.drawing.mesh.visible and "no equilibrium" in tab.text.content
    # At the singularity itself, unloaded, the compliance is infinite along the locked
    # motion: still drawn, clipped.
    boxes = session.view(DynamicsView).mass_handles
    typed(session, boxes["platform_mass"], 0.0)
    go(session, first_kind_pose())
    assert session.state.pose_state.kind == "first kind"
    assert tab.clipped and tab.drawing.mesh.visible
    typed(session, boxes["platform_mass"], 100.0)
    tab.show_ellipsoid.value = False


def compute_workspace(session, pose) -> None:
    panel = session.view(WorkspaceView)
    panel.resolution.value = str(FAST)
    go(session, pose)
    assert panel.compute()
    wait(panel.job, timeout=60, what="the workspace")


def test_the_map_colours_follow_the_cores_stiffness_map_on_the_workspaces_slice(session):
    view = session.view(StiffnessMapView)
    view.toggle.value = True
    assert "Compute a workspace first" in view.legend.content
    orientation = np.radians([4.0, -2.0, 10.0])
    compute_workspace(session, np.concatenate([[0.0, 0.0, 2000.0], orientation]))
    ws = session.state.workspace
    assert ws is session.view(WorkspaceView).result.workspace
    # At the height of a grid layer the slice is that layer of the workspace.
    k = int(np.argmin(np.abs(ws.axes[2] - 1800.0)))
    go(session, np.concatenate([[0.0, 0.0, ws.axes[2][k]], orientation]))
    seen = []
    while view.job.busy:
        seen.append(view.progress.value)
        time.sleep(0.005)
    seen.append(view.progress.value)
    assert seen == sorted(seen) and seen[-1] == 100.0
    core = stiffness_map(
        DEFAULT,
        ActuatorStiffness(DEFAULT_MOTOR_STIFFNESS, DEFAULT_PISTON_STIFFNESS),
        (ws.axes[0], ws.axes[1], [ws.axes[2][k]]),
        ws.orientation,
    )
    np.testing.assert_array_equal(core.reachable[:, :, 0], ws.inside[:, :, k])
    values = core.translational[:, :, 0]
    idx = np.nonzero(ws.inside[:, :, k])
    assert len(idx[0]) > 50 and np.isfinite(values[idx]).all()
    points = np.stack(
        [ws.axes[0][idx[0]], ws.axes[1][idx[1]], np.full(len(idx[0]), ws.axes[2][k])], 1
    )
    np.testing.assert_array_equal(view.cloud.points, points.astype(np.float32))
    # Each colour is its value's place between the weakest and the stiffest, in log scale.
    v = values[idx]
    expected = (np.log(v) - np.log(v.min())) / (np.log(v.max()) - np.log(v.min()))
    colors = np.asarray(view.cloud.colors, dtype=float)
    place = (colors - WEAK_COLOR) / (STIFF_COLOR - WEAK_COLOR)
    # To the rounding of each channel to a whole number.
    rounding = 0.5 / np.abs(STIFF_COLOR - WEAK_COLOR) + 1e-9
    assert np.all(np.abs(place - expected[:, None]) <= rounding)
    assert si_text(v.min(), "N/m") in view.legend.content
    assert si_text(v.max(), "N/m") in view.legend.content
    # Softer motors: recomputed with them.
    typed(session, session.view(StiffnessView).boxes["motor"], 2e7)
    wait(view.job, timeout=20, what="the map")
    soft = stiffness_map(
        DEFAULT,
        ActuatorStiffness(2e7, DEFAULT_PISTON_STIFFNESS),
        (ws.axes[0], ws.axes[1], [ws.axes[2][k]]),
        ws.orientation,
    )
    # The same to rounding: the view computes the slice in parts (other batch sizes).
    np.testing.assert_allclose(view.map.translational, soft.translational, rtol=1e-9)
    view.toggle.value = False
    assert view.cloud is None and view.map is None and view.legend.content == ""
    assert not view.progress.visible


def test_a_new_workspace_cancels_the_old_map(session):
    view = session.view(StiffnessMapView)
    compute_workspace(session, DEFAULT.reset_pose)
    first = session.state.workspace
    view.toggle.value = True
    wait(view.job, timeout=20, what="the map")
    assert view.source is first and view.cloud is not None
    # Another workspace: the same grid at another orientation.
    other = replace(first, orientation=np.radians([0.0, 0.0, 20.0]))
    # Holding the lock, the first workspace's map is on its way when the other arrives.
    with session.state.changing():
        go(session, DEFAULT.reset_pose + [0.0, 0.0, -100.0, 0.0, 0.0, 0.0])
        assert view.job.busy
        session.state.set_workspace(DEFAULT, other)
        assert view.cloud is None and view.map is None  # the old map is gone at once
    wait(view.job, timeout=20, what="the new map")
    assert view.source is other and view.progress.value == 100.0
    np.testing.assert_array_equal(view.map.axes[0], other.axes[0])
    np.testing.assert_array_equal(view.map.orientation, other.orientation)
    view.toggle.value = False
