"""The Dynamics tab without a browser: the efforts of every motion and of the recorded samples
are the core's inverse dynamics of the same inputs; bad mass and motion inputs are refused
with the core's message and keep the previous results."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sessions import last_log, typed, wait
from support import DEFAULT

from app.views.dynamics import MAX_SAMPLES, DynamicsView
from app.views.file import FileView
from app.views.pose import PoseView
from hybridpm import reachability
from hybridpm.dynamics import MassProperties, inverse_dynamics
from hybridpm.kinematics.trajectory import circle, from_samples, hold, quintic, sine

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


def set_mass(session, **values) -> None:
    panel = session.view(DynamicsView)
    for field, value in {**MASS_INPUTS, **values}.items():
        typed(session, panel.mass_handles[field], value)


def compute_dynamics(panel) -> bool:
    """Press Compute and wait for the result; True when it was computed."""
    before = panel.result
    panel.compute()
    wait(panel.job, timeout=60, what="the dynamics")
    return panel.result is not before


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
