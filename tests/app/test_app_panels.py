"""The Dynamics and Synthesis tabs of the app (issues 6 and 7).

In-process checks set the panels' handle values from Python on one shared page and compare
what the panels show with the core functions called here independently; browser checks
drive the page with Playwright.
"""

from __future__ import annotations

import math
from io import BytesIO

import numpy as np
import pytest
from browser import number_box, open_page, open_tab, set_number, wait_for
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import DEFAULT, reachable_poses

from app.panel_dynamics import MAX_SAMPLES, live_efforts
from app.panel_synthesis import MAX_LISTED
from hybridpm import reachability
from hybridpm.dynamics.inverse import inverse_dynamics
from hybridpm.dynamics.massprops import MassProperties
from hybridpm.dynamics.statics import holding_efforts
from hybridpm.kinematics.trajectory import circle, from_samples, hold, quintic, sine
from hybridpm.synthesis.cassom import PLATFORM_SHAPES, enumerate_structures, synthesize, violations

GRAVITY = 9.81
#: Mass inputs of the comparisons, by field of the panel (kg, mm, kg m^2); see core_massprops.
MASS_INPUTS = {
    "platform_mass": 80.0,
    "payload_mass": 5.0,
    "payload_offset": (10.0, -20.0, 50.0),
    "motor_inertia": 0.2,
    "rod_mass": 3.0,
}
POSE = np.array([100.0, -50.0, 1900.0, math.radians(2.0), math.radians(-1.0), math.radians(5.0)])


def core_massprops(platform=80.0, payload=5.0, offset=(10.0, -20.0, 50.0), inertia=0.2, rod=3.0):
    """The mass properties the panel should build, from the core directly (SI units)."""
    return MassProperties.uniform(
        platform,
        DEFAULT.outer_radius / 1000.0,
        payload=payload,
        payload_com=np.array(offset) / 1000.0,
        motor_inertia=inertia,
        rod_mass=rod,
    )


@pytest.fixture(scope="module")
def session(app, browser):
    """One page shared by the in-process checks; each check sets the inputs it relies on.

    The browser checks come first in this file, so this page is not open (and drawing)
    while they run."""
    page, session = open_page(browser, app)
    yield session
    page.close()


def set_mass(panel, **values) -> None:
    for field, value in {**MASS_INPUTS, **values}.items():
        panel.mass_handles[field].value = value


def last_log(session) -> str:
    return session.log[-1]


# ------------------------------------------------------------------ browser


def _text(page) -> str:
    return page.locator("body").inner_text()


def _plot_png(page, index: int) -> bytes:
    return page.locator(".uplot-container").nth(index).screenshot()


def test_dynamics_tab_in_the_browser(app, browser):
    page, session = open_page(browser, app)
    panel = session.dynamics_panel
    # The live efforts sit under the actuator readouts on every tab.
    wait_for(lambda: f"{100.0 * GRAVITY / 3:.1f}" in _text(page), what="the holding forces")
    open_tab(page, "Dynamics")
    set_number(page, "Platform mass (kg)", 150)
    wait_for(lambda: panel.mass.platform_mass == 150.0, what="the new mass")
    wait_for(lambda: f"{150.0 * GRAVITY / 3:.1f}" in _text(page), what="the new holding forces")
    # A negative mass is refused with the core's message and the box shows 150 again.
    set_number(page, "Platform mass (kg)", -5)
    wait_for(lambda: "mass must be finite and >= 0, got -5.0" in _text(page), what="the refusal")
    wait_for(
        lambda: float(number_box(page, "Platform mass (kg)").input_value()) == 150.0,
        what="the old mass back",
    )
    page.get_by_role("button", name="Compute").click()
    wait_for(lambda: "Computed" in _text(page), what="the results")
    wait_for(lambda: page.locator(".uplot-container canvas").count() >= 2, what="the plots")
    assert "Motor torques (N m)" in _text(page) and "Piston forces (N)" in _text(page)
    page.wait_for_timeout(500)
    first = _plot_png(page, 0)
    peak = panel.result.peak_efforts[0]
    assert f"{peak:.4g} N m" in _text(page)
    # A shorter motion needs larger torques: new numbers and a new curve.
    set_number(page, "Duration (s)", 0.5)
    wait_for(lambda: panel.params["duration"].value == 0.5, what="the new duration")
    page.get_by_role("button", name="Compute").click()
    wait_for(lambda: panel.result.times[-1] == 0.5, what="the new results")
    new_peak = panel.result.peak_efforts[0]
    assert new_peak != peak
    wait_for(lambda: f"{new_peak:.4g} N m" in _text(page), what="the new peak in the page")
    page.wait_for_timeout(500)
    from PIL import Image

    before = np.asarray(Image.open(BytesIO(first)).convert("L"), dtype=float)
    after = np.asarray(Image.open(BytesIO(_plot_png(page, 0))).convert("L"), dtype=float)
    assert before.shape == after.shape and np.abs(before - after).mean() > 0.5
    # During the demonstration the efforts of the motion are shown beside the holding ones.
    open_tab(page, "Analysis")
    page.get_by_role("checkbox", name="Demonstration").check()
    wait_for(lambda: "moving" in _text(page), what="the moving efforts")
    session.stop_demo("test")
    page.close()


def test_synthesis_tab_in_the_browser(app, browser):
    page, session = open_page(browser, app)
    open_tab(page, "Synthesis")
    wait_for(lambda: "class 3, type 4-6-6, kind 5, order 6" in _text(page), what="the example")
    # One more triangle: N = 19 and W = 6 cannot give a whole number of connections.
    set_number(page, "Triangles", 1)
    wait_for(lambda: "condition 7" in _text(page), what="the condition message")
    assert "Invalid specification (B = 4, N = 19)" in _text(page)
    assert session.synthesis_panel.structure is None
    set_number(page, "Triangles", 0)
    wait_for(lambda: "Valid structure" in _text(page), what="the structure again")
    page.get_by_role("checkbox", name="List valid structures").check()
    count = len(enumerate_structures(6, 6, 3))
    wait_for(
        lambda: f"{count} valid structures with at most 3 platforms" in _text(page),
        what="the enumeration",
    )
    set_number(page, "Max platforms", 2)
    count = len(enumerate_structures(6, 6, 2))
    wait_for(
        lambda: f"{count} valid structures with at most 2 platforms" in _text(page),
        what="the smaller enumeration",
    )
    page.close()


# ------------------------------------------------------------------ dynamics


def test_live_efforts_at_the_reset_pose_carry_the_weight_on_the_pistons(session):
    panel = session.dynamics_panel
    set_mass(panel, payload_mass=0.0, motor_inertia=0.0, rod_mass=0.0)
    session.set_pose(DEFAULT.reset_pose, sliders=True)
    # All legs vertical: the motor legs take no vertical load, each piston a third.
    np.testing.assert_allclose(panel.holding[:3], 0.0, atol=1e-9)
    np.testing.assert_allclose(panel.holding[3:], 80.0 * GRAVITY / 3, rtol=1e-12)
    assert panel.moving is None
    assert f"| Piston 2 (N) | {80.0 * GRAVITY / 3:.1f} |" in panel.live_table.content
    assert "| Motor 1 (N m) | 0.00 |" in panel.live_table.content


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pose=reachable_poses())
def test_live_efforts_follow_every_pose_change(session, pose):
    panel = session.dynamics_panel
    set_mass(panel)
    session.set_pose(pose, sliders=False)
    session.settle()
    expected = holding_efforts(DEFAULT, core_massprops(), pose)
    np.testing.assert_allclose(panel.holding, expected, rtol=1e-10, atol=1e-9)
    table = panel.live_table.content
    assert f"| Motor 3 (N m) | {round(expected[2], 2) + 0.0:.2f} |" in table
    assert f"| Piston 1 (N) | {round(expected[3], 1) + 0.0:.1f} |" in table


@settings(max_examples=20, deadline=None)
@given(
    pose=reachable_poses(),
    steps=st.lists(st.floats(-3.0, 3.0), min_size=12, max_size=12),
    wrap=st.booleans(),
)
def test_moving_efforts_are_the_dynamics_through_the_last_three_poses(pose, steps, wrap):
    rate = 30.0
    delta = np.array(steps).reshape(2, 6) * [1.0, 1.0, 1.0, 0.01, 0.01, 0.01]
    poses = np.array([pose, pose + delta[0], pose + delta[0] + delta[1]])
    mass = core_massprops()
    shown = poses.copy()
    if wrap:  # angles as a wrapping display would give them: the motion is the same
        shown[1, 5] += 2 * np.pi
        shown[2, 3] -= 2 * np.pi
    holding, moving = live_efforts(DEFAULT, mass, shown, rate)
    # Independent route: the spline through three samples is their parabola.
    traj = from_samples(np.arange(3) / rate, poses)
    expected = inverse_dynamics(DEFAULT, mass, traj).efforts[-1]
    np.testing.assert_allclose(moving, expected, rtol=1e-8, atol=1e-6)
    np.testing.assert_allclose(holding, holding_efforts(DEFAULT, mass, poses[-1]), atol=1e-6)
    assert live_efforts(DEFAULT, mass, shown[-2:], rate)[1] is None


def test_the_demonstration_shows_the_moving_efforts(session):
    panel = session.dynamics_panel
    set_mass(panel)
    session.reset_position()
    session.start_demo()
    try:
        wait_for(lambda: panel.moving is not None, what="moving efforts")
        wait_for(lambda: np.linalg.norm(session.pose[:3] - DEFAULT.reset_pose[:3]) > 5.0)
    finally:
        session.stop_demo("test")
    session.settle()
    history = np.array(panel._history)
    assert history.shape == (3, 6)
    np.testing.assert_array_equal(history[-1], session.pose)
    traj = from_samples(np.arange(3) / 30.0, history)
    np.testing.assert_allclose(
        panel.moving, inverse_dynamics(DEFAULT, core_massprops(), traj).efforts[-1], atol=1e-6
    )
    assert "moving" in panel.live_table.content
    # The next pose change by hand is at rest again.
    session.pose_sliders[0].value = 10.0
    session.settle()
    assert panel.moving is None and "moving" not in panel.live_table.content


def test_bad_mass_inputs_are_rejected_with_the_core_message(session):
    panel = session.dynamics_panel
    set_mass(panel)
    for field, bad, call in [
        ("platform_mass", -5.0, lambda: core_massprops(platform=-5.0)),
        ("payload_mass", -1.0, lambda: core_massprops(payload=-1.0)),
        ("motor_inertia", -0.5, lambda: core_massprops(inertia=-0.5)),
        ("rod_mass", float("inf"), lambda: core_massprops(rod=float("inf"))),
        ("payload_offset", (float("nan"), 0.0, 0.0), lambda: core_massprops(offset=(np.nan, 0, 0))),
    ]:
        with pytest.raises(ValueError) as core:
            call()
        panel.mass_handles[field].value = bad
        assert str(core.value) in last_log(session)
        assert "the previous value" in last_log(session)
        assert panel.mass_handles[field].value == MASS_INPUTS[field]
        assert getattr(panel.mass, field) == MASS_INPUTS[field]
    session.set_pose(POSE)
    session.settle()
    np.testing.assert_allclose(panel.holding, holding_efforts(DEFAULT, core_massprops(), POSE))
    # A good value is taken and the live efforts follow at once.
    panel.mass_handles["payload_mass"].value = 40.0
    np.testing.assert_allclose(
        panel.holding, holding_efforts(DEFAULT, core_massprops(payload=40.0), POSE)
    )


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
    panel = session.dynamics_panel
    set_mass(panel)
    session.set_pose(POSE, sliders=True)
    params, make = CASES[kind]
    _set_motion(panel, kind, duration=1.5, samples=121, **params)
    assert panel.compute()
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
    panel = session.dynamics_panel
    set_mass(panel)
    session.clear_data()
    _set_motion(panel, "Recording", samples=60)
    previous = panel.result
    assert not panel.compute()
    assert "the recording holds 0 sample(s)" in panel.message.content
    assert panel.result is previous
    session.sample_toggle.value = True
    for x, yaw in [(0.0, 0.0), (80.0, 4.0), (150.0, 6.0), (190.0, 9.0)]:
        session.pose_sliders[0].value = x
        session.pose_sliders[5].value = yaw
    session.sample_toggle.value = False
    rows = session.recording.rows()
    assert panel.compute()
    poses = rows[:, 1:7].copy()
    poses[:, 3:] = np.radians(poses[:, 3:])
    expected = inverse_dynamics(DEFAULT, core_massprops(), from_samples(rows[:, 0], poses, 60))
    np.testing.assert_allclose(panel.force_plot.data[0], expected.times)
    np.testing.assert_allclose(panel.result.efforts, expected.efforts, rtol=1e-10, atol=1e-9)


def test_bad_motion_parameters_keep_the_previous_results(session):
    panel = session.dynamics_panel
    set_mass(panel)
    session.set_pose(POSE, sliders=True)
    _set_motion(panel, "Hold", duration=1.0, samples=11)
    assert panel.compute()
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
        assert not panel.compute()
        assert str(core.value) in panel.message.content
        assert str(core.value) in last_log(session)
        assert panel.result is shown
    _set_motion(panel, "Hold", samples=MAX_SAMPLES + 1)
    assert not panel.compute()
    assert f"at most {MAX_SAMPLES:,}" in panel.message.content
    _set_motion(panel, "Circle", radius=300.0, period=4.0, samples=201)


def test_out_of_limits_near_singular_and_singular_motions(session):
    panel = session.dynamics_panel
    set_mass(panel)
    session.reset_position()
    # Above the pistons' maximum: computed, with the limits of the first sample beyond.
    _set_motion(
        panel,
        "Quintic to target",
        target_position=(0.0, 0.0, 3500.0),
        target_angles=(0.0, 0.0, 0.0),
        duration=2.0,
        samples=101,
    )
    assert panel.compute()
    traj = quintic(DEFAULT.reset_pose, [0, 0, 3500, 0, 0, 0], 2.0, 101)
    reach = reachability(DEFAULT, traj.poses)
    first = int(np.flatnonzero(~reach.ok)[0])
    assert f"{(~reach.ok).sum()} samples outside the limits" in panel.message.content
    assert f"first at t = {traj.times[first]:.4g} s" in panel.message.content
    assert "; ".join(reach.reasons(first)) in panel.message.content
    assert "Piston 1" in reach.reasons(first)[0]
    # Down to 1 mm above the base: the legs nearly lie in the base plane.
    panel.params["target_position"].value = (0.0, 0.0, 1.0)
    assert panel.compute()
    assert "near a singularity at t = 2 s" in panel.message.content
    computed = panel.result
    # Onto the base itself: no finite efforts, the previous results stay.
    panel.params["target_position"].value = (0.0, 0.0, 0.0)
    assert not panel.compute()
    assert "no finite efforts at t = 2 s, a singular pose" in panel.message.content
    assert panel.result is computed


# ----------------------------------------------------------------- synthesis


def set_synthesis(panel, lambda_, dof, counts) -> None:
    """Set the inputs; non-zero counts first, so no step leaves every count at zero."""
    panel.inputs["lambda_"].value = lambda_
    panel.inputs["dof"].value = dof
    order = sorted(PLATFORM_SHAPES, key=lambda k: counts[k] == 0)
    for name in order:
        panel.inputs[name].value = counts[name]


def test_synthesis_starts_at_the_worked_example_of_section_3_2(session):
    panel = session.synthesis_panel
    set_synthesis(panel, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2})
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


@settings(max_examples=40, deadline=None)
@given(
    lambda_=st.integers(2, 6),
    dof=st.integers(0, 8),
    counts=st.lists(st.integers(0, 3), min_size=4, max_size=4).filter(any),
)
def test_synthesis_shows_the_core_structure_or_its_broken_conditions(session, lambda_, dof, counts):
    panel = session.synthesis_panel
    named = dict(zip(PLATFORM_SHAPES, counts, strict=True))
    set_synthesis(panel, lambda_, dof, named)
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
    panel = session.synthesis_panel
    set_synthesis(panel, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2})
    for name, bad, call in [
        ("triangles", -1, lambda: synthesize(6, 6, -1, 1, 0, 2)),
        ("lambda_", 7, lambda: synthesize(7, 6, 0, 1, 0, 2)),
        ("dof", -2, lambda: synthesize(6, -2, 0, 1, 0, 2)),
    ]:
        with pytest.raises(ValueError) as core:
            call()
        kept = panel.inputs[name].value
        panel.inputs[name].value = bad
        assert str(core.value) in last_log(session)
        assert panel.inputs[name].value == kept == panel.values[name]
    panel.inputs["quadrilaterals"].value = 0
    panel.inputs["hexagons"].value = 0  # would leave no platform at all
    assert "at least one platform is needed" in last_log(session)
    assert panel.inputs["hexagons"].value == 2 and panel.structure.platforms == 2


def test_enumeration_lists_exactly_the_valid_structures_within_a_bound(session):
    panel = session.synthesis_panel
    set_synthesis(panel, 6, 6, {"triangles": 0, "quadrilaterals": 1, "pentagons": 0, "hexagons": 2})
    panel.enumerate_toggle.value = True
    panel.max_platforms.value = 3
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
    panel.max_platforms.value = 12
    assert len(panel.found) == len(enumerate_structures(6, 6, 12)) > MAX_LISTED
    assert f"the first {MAX_LISTED} shown" in panel.listing.content
    # Out of the core's range: rejected with its message, the last bound kept.
    with pytest.raises(ValueError) as core:
        enumerate_structures(6, 6, 31)
    panel.max_platforms.value = 31
    assert str(core.value) in last_log(session) and panel.max_platforms.value == 12
    # Changing lambda lists its structures at once; switching off clears the list.
    panel.inputs["lambda_"].value = 3
    assert panel.found == enumerate_structures(3, 6, 12)
    panel.enumerate_toggle.value = False
    assert panel.found == [] and panel.listing.content == ""
    assert not panel.max_platforms.visible
