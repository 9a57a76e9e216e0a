"""Closed-loop simulation: settling on the forward kinematics, tracking, saturation, events,
chunks, noise and clear errors."""

import math

import numpy as np
import pytest
from support import DEFAULT, perturbed, random_poses

from hybridpm import Design, conditioning, forward_kinematics, inverse_kinematics
from hybridpm.dynamics.massprops import MassProperties
from hybridpm.dynamics.simulate import MAX_STEPS, Simulation, simulate
from hybridpm.kinematics import trajectory as tr
from hybridpm.kinematics.trajectory_spec import parse_spec

PERTURBED = perturbed(DEFAULT, 3)
MASS = MassProperties.uniform(100.0, 1.5)
WORKED = MassProperties.uniform(150.0, 1.5, payload=50.0)
QUINTIC = "quintic:150,-100,2200,5.7,-2.9,11.5:1.5"


def _move_and_hold(design, goal, move, hold, samples=101):
    """Rest to rest from the reset pose to ``goal`` in ``move`` s, then ``hold`` s there."""
    a = tr.quintic(design.reset_pose, goal, move, samples)
    b = tr.hold(goal, hold, samples)
    return tr.Trajectory(
        np.concatenate([a.times, b.times[1:] + move]),
        *(
            np.concatenate([x, y[1:]])
            for x, y in (
                (a.poses, b.poses),
                (a.pose_rates, b.pose_rates),
                (a.pose_accelerations, b.pose_accelerations),
            )
        ),
    )


@pytest.mark.parametrize("design", [DEFAULT, PERTURBED], ids=["default", "perturbed"])
def test_driven_actuators_settle_on_hybridpm_forward_kinematics(design):
    for goal in random_poses(design, 1, seed=11):
        traj = _move_and_hold(design, goal, 0.3, 0.4)
        # Finer physics steps make the soft equalities stiffer (their gap goes as dt^2).
        result = simulate(design, MASS, traj, max_timestep=2.5e-4)
        assert result.complete and not result.events
        final = result.actuators[-1]
        np.testing.assert_allclose(final, inverse_kinematics(design, goal), rtol=1e-6)
        fk = forward_kinematics(design, final, guess=goal).pose
        assert np.abs(result.poses[-1, :3] - fk[:3]).max() < 1e-6 * design.outer_radius
        assert np.abs(result.poses[-1, 3:] - fk[3:]).max() < 1e-6


def test_feedforward_alone_tracks_a_smooth_motion_with_integration_error_only():
    traj, _ = parse_spec(QUINTIC, DEFAULT)
    coarse = simulate(DEFAULT, WORKED, traj, controller="feedforward")
    assert coarse.max_position_error < 0.3  # mm over a 1.5 s, 350 mm move
    assert math.degrees(coarse.max_orientation_error) < 0.02
    # MuJoCo's Euler steps are first order: four times finer steps, about four times less
    # error, so what is left is integration, not a difference of the models.
    fine = simulate(DEFAULT, WORKED, traj, controller="feedforward", max_timestep=2.5e-4)
    assert fine.max_position_error < coarse.max_position_error / 3
    assert fine.max_orientation_error < coarse.max_orientation_error / 3


@pytest.mark.parametrize(
    ("design", "spec"),
    [
        (DEFAULT, "circle:300:2"),
        (DEFAULT, QUINTIC),
        (DEFAULT, "sine:z:150:1:1"),
        (PERTURBED, "sine:yaw:20:0.5:2"),
    ],
)
def test_computed_torque_tracks_the_worked_trajectories(design, spec):
    traj, _ = parse_spec(spec, design)
    result = simulate(design, WORKED, traj)
    assert result.complete and not result.events
    assert result.max_position_error < 0.25  # mm
    assert math.degrees(result.max_orientation_error) < 0.01
    assert result.constraint_gap.max() < 0.01  # mm


def test_without_feedforward_gravity_leaves_a_steady_error():
    traj, _ = parse_spec(QUINTIC, DEFAULT)
    pd = simulate(DEFAULT, WORKED, traj, controller="pd")
    computed = simulate(DEFAULT, WORKED, traj)
    assert pd.max_position_error > 50 * computed.max_position_error
    # The steady sag: the weight on each piston over its gain kp M0 (kp = 900 / s^2).
    assert pd.position_error[-1] > 10.0


def test_saturating_the_motors_grows_the_error_and_is_reported():
    traj, _ = parse_spec(QUINTIC, DEFAULT)
    free = simulate(DEFAULT, WORKED, traj)
    limit = 0.7 * free.peak_efforts[:3].max()
    capped = simulate(DEFAULT, WORKED, traj, max_torque=limit)
    assert capped.saturated and not free.saturated
    assert capped.max_position_error > 10 * free.max_position_error
    assert np.abs(capped.efforts[:, :3]).max() <= limit * (1 + 1e-12)
    assert np.abs(capped.requested[:, :3]).max() > limit
    saturations = [e for e in capped.events if e.kind == "saturation"]
    assert {e.subject for e in saturations} <= {"Motor 1", "Motor 2", "Motor 3"}
    assert all("saturated" in e.message and e.start <= e.end for e in saturations)


def test_a_run_in_chunks_is_the_run_in_one_go_and_can_stop():
    traj, _ = parse_spec("circle:200:0.6", DEFAULT)
    whole = simulate(DEFAULT, MASS, traj)
    sim = Simulation(DEFAULT, MASS, traj)
    assert sim.step(300) == 300 and sim.progress == pytest.approx(300 / sim.total)
    partial = sim.result()
    assert len(partial) == 300 and not partial.complete
    np.testing.assert_array_equal(partial.poses, whole.poses[:300])
    while not sim.done:
        sim.step(137)
    chunked = sim.result()
    assert chunked.complete and sim.step(10) == 0
    for name in ("poses", "actuators", "efforts", "position_error", "constraint_gap"):
        np.testing.assert_array_equal(getattr(chunked, name), getattr(whole, name))
    stopped = Simulation(DEFAULT, MASS, traj).run(chunk=100, progress=lambda f: False)
    assert len(stopped) == 100 and not stopped.complete


def test_the_commanded_series_interpolates_the_reference():
    goal = DEFAULT.reset_pose + np.array([150.0, -100.0, 200.0, 0.1, -0.05, 0.2])
    coarse = tr.quintic(DEFAULT.reset_pose, goal, 1.0, 101)
    result = simulate(DEFAULT, MASS, coarse)
    exact = tr.quintic(DEFAULT.reset_pose, goal, 1.0, len(result))
    np.testing.assert_allclose(result.times, exact.times)
    assert np.abs(result.commanded - exact.poses).max() < 1e-4
    np.testing.assert_allclose(
        result.commanded_actuators, inverse_kinematics(DEFAULT, exact.poses), atol=1e-4
    )


def test_the_simulated_pose_is_the_platform_body_pose_and_plays_back():
    traj, _ = parse_spec("sine:yaw:20:1:0.6", DEFAULT)
    sim = Simulation(DEFAULT, MASS, traj)
    result = sim.run()
    np.testing.assert_allclose(result.poses[-1], sim.model.pose(sim.data), atol=1e-12)
    simulated, commanded = result.pose_at(0.3004)
    i = result.index(0.3004)
    assert result.times[i] == pytest.approx(0.3)
    np.testing.assert_array_equal(simulated, result.poses[i])
    np.testing.assert_array_equal(commanded, result.commanded[i])
    assert result.index(-1.0) == 0 and result.index(9.0) == len(result) - 1


def test_sensor_noise_is_seeded_and_shakes_the_efforts():
    traj, _ = parse_spec("rest:0.3", DEFAULT)
    noise = {"position_noise": [1e-4] * 3 + [0.05] * 3, "rate_noise": 1e-3}
    a = simulate(DEFAULT, MASS, traj, seed=5, **noise)
    b = simulate(DEFAULT, MASS, traj, seed=5, **noise)
    c = simulate(DEFAULT, MASS, traj, seed=6, **noise)
    clean = simulate(DEFAULT, MASS, traj)
    np.testing.assert_array_equal(a.efforts, b.efforts)
    assert not np.array_equal(a.efforts, c.efforts)
    # The same noise whatever the chunks: the app steps in chunks of its own.
    chunked = Simulation(DEFAULT, MASS, traj, seed=5, **noise).run(chunk=37)
    np.testing.assert_array_equal(chunked.efforts, a.efforts)
    # At rest the clean efforts hold still; the noisy ones jump from step to step by about
    # Kp times the position noise.
    assert np.abs(np.diff(clean.efforts[50:], axis=0)).max() < 1e-3
    assert np.abs(np.diff(a.efforts[:, 3:], axis=0)).max() > 1.0


def test_a_sagging_pd_reports_the_limits_it_crosses():
    traj, _ = parse_spec("quintic:0,0,1010,0,0,0:1", DEFAULT)  # pistons 10 mm above minimum
    result = simulate(DEFAULT, MASS, traj, controller="pd")
    limits = {e.subject for e in result.events if e.kind == "limit"}
    assert {"Piston 1", "Piston 2", "Piston 3"} <= limits
    assert all(e.end == pytest.approx(1.0) for e in result.events)
    assert not simulate(DEFAULT, MASS, traj).events


def test_an_approached_singularity_is_reported_where_it_is():
    design = Design(1000.0, 1500.0, 2000.0, piston_range=(1000.0, 3500.0))
    traj, _ = parse_spec("sine:yaw:-112:0.25:1", design)
    result = simulate(design, MASS, traj, near_singular=0.08)
    [event] = [e for e in result.events if e.kind == "singularity"]
    near = result.times[conditioning(design, result.poses)[0] < 0.08]
    # The poses are checked at 50 Hz: the event is within a check of the crossing.
    assert event.start == pytest.approx(near[0], abs=0.021)
    assert event.end == pytest.approx(near[-1], abs=0.021)


def test_a_diverging_simulation_stops_and_says_so(capfd, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo's own handler would write MUJOCO_LOG.TXT here
    traj, _ = parse_spec("circle:200:1", DEFAULT)
    result = simulate(DEFAULT, MASS, traj, kp=1e6, kd=2000.0)
    assert not result.complete and len(result) < 100
    [event] = [e for e in result.events if e.kind == "diverged"]
    assert "MuJoCo" in event.message and "unstable" in event.message
    assert capfd.readouterr() == ("", "") and not list(tmp_path.iterdir())


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"controller": "lqr"}, "unknown controller 'lqr'"),
        ({"kp": -1.0}, r"kp must be finite, >= 0 and at most 1e\+12"),
        ({"kd": [1.0, 2.0]}, "kd must be one number or six"),
        ({"rate": 0.0}, "rate must be positive"),
        ({"rate": 1e6}, f"the most is {MAX_STEPS}"),
        ({"position_noise": math.nan}, "position_noise must be finite"),
        ({"max_torque": 0.0}, "max_torque must be positive"),
    ],
)
def test_bad_options_are_named(options, message):
    traj, _ = parse_spec("rest:1", DEFAULT)
    with pytest.raises(ValueError, match=message):
        Simulation(DEFAULT, MASS, traj, **options)


def test_an_unreachable_trajectory_is_refused_with_the_reason():
    traj, _ = parse_spec("quintic:0,0,3200,0,0,0:1", DEFAULT)
    with pytest.raises(ValueError, match=r"leaves the design's limits at t = 0\.\d+ s: Piston 1"):
        Simulation(DEFAULT, MASS, traj)
    with pytest.raises(ValueError, match="trajectory must be a Trajectory"):
        Simulation(DEFAULT, MASS, traj.poses)
