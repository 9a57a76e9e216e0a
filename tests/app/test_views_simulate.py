"""The Simulate mode without a browser: a run is the core's Simulation of the same inputs,
with progress, cancellation and one simulation at a time; its playback shows the simulated
platform and the commanded ghost at the times the player asks for (a clock moved by hand);
the export loads in MuJoCo; bad input is refused with the core's message.  Over 400 lines:
the running, export and playback tests share the set-up helpers below."""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import pytest
from browser import FakeClock, wait_for
from scipy.spatial.transform import Rotation
from sessions import press, typed, wait
from support import DEFAULT, perturbed
from viser.transforms import SO3

from app.jobs import Scheduler
from app.session import Session
from app.surface import Surface
from app.views import simulate as simulate_module
from app.views.dynamics import MAX_SAMPLES, DynamicsView
from app.views.scene import SceneView
from app.views.simcharts import SimulationChartsView
from app.views.simulate import MUJOCO, WAITING, SimulateView
from app.views.simwatch import SimulationWatchView
from hybridpm.dynamics import MassProperties
from hybridpm.dynamics.simulate import Simulation
from hybridpm.io.ikd import parse_ikd
from hybridpm.kinematics.trajectory import from_samples
from hybridpm.kinematics.trajectory_spec import parse_spec

#: Series of a result that a run must reproduce exactly.
SERIES = (
    "times",
    "commanded",
    "poses",
    "commanded_actuators",
    "actuators",
    "actuator_rates",
    "efforts",
    "requested",
    "position_error",
    "orientation_error",
    "constraint_gap",
)


def set_up(panel, spec="circle:100:0.4", samples=81, **controls) -> None:
    """Fill the Run tab: a spec motion and the controller boxes given (others as they are)."""
    panel.motion.value = "Trajectory spec"
    panel.spec.value = spec
    panel.samples.value = samples
    panel.autoplay.value = False
    for name, value in controls.items():
        getattr(panel, name).value = value


def run(panel) -> bool:
    """Press Run and wait for the end; True when a new result was opened."""
    before = panel.state.simulation.result
    press(panel.run_button)
    wait(panel.job, timeout=60, what="the simulation")
    return panel.state.simulation.result is not before


def rotation(pose) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), by scipy."""
    return Rotation.from_euler("ZYX", [pose[5], pose[4], pose[3]]).as_matrix()


def assert_frame_at(frame, pose) -> None:
    np.testing.assert_allclose(frame.position, pose[:3], atol=1e-4)
    np.testing.assert_allclose(SO3(np.asarray(frame.wxyz)).as_matrix(), rotation(pose), atol=1e-6)


def core_result(design, massprops, spec="circle:100:0.4", samples=81, **options):
    traj, _ = parse_spec(spec, design, samples)
    return Simulation(design, massprops, traj, **options).run()


# ------------------------------------------------------------------ running


def test_a_run_is_the_cores_simulation_of_the_same_inputs_and_progress_reaches_100(session):
    panel = session.view(SimulateView)
    # The session's load, entered in the Dynamics tab.
    dynamics = session.view(DynamicsView)
    typed(session, dynamics.mass_handles["payload_mass"], 20.0)
    typed(session, dynamics.mass_handles["payload_offset"], (0.0, 0.0, 100.0))
    set_up(
        panel,
        controller="pd",
        kp=400.0,
        kd=40.0,
        max_torque=150.0,
        max_force=3000.0,
        position_noise=(0.01, 0.02),
        rate_noise=(0.1, 0.2),
        seed=3,
    )
    assert run(panel)
    assert panel.progress.value == 100.0 and not panel.progress.visible
    assert panel.cancel_button.disabled
    massprops = MassProperties.uniform(
        100.0, DEFAULT.platform_outer / 1000.0, payload=20.0, payload_com=np.array([0.0, 0.0, 0.1])
    )
    noise = np.radians([0.01] * 3 + [0.0] * 3) + np.array([0.0] * 3 + [0.02] * 3)
    rate_noise = np.radians([0.1] * 3 + [0.0] * 3) + np.array([0.0] * 3 + [0.2] * 3)
    expected = core_result(
        DEFAULT,
        massprops,
        controller="pd",
        kp=400.0,
        kd=40.0,
        max_torque=150.0,
        max_force=3000.0,
        position_noise=noise,
        rate_noise=rate_noise,
        seed=3,
    )
    result = session.state.simulation.result
    for name in SERIES:
        np.testing.assert_array_equal(getattr(result, name), getattr(expected, name), err_msg=name)
    assert result.events == expected.events and result.complete
    assert "**Simulated** circle\\:100\\:0\\.4\\, pd" in panel.status.content
    # The charts hold the series (under 1000 samples: every one) and the summary the peaks.
    charts = session.view(SimulationChartsView)
    t, position, orientation, saturated, *others = charts.error_chart.data
    np.testing.assert_array_equal(t, expected.times)
    np.testing.assert_allclose(position, expected.position_error)
    np.testing.assert_allclose(orientation, np.degrees(expected.orientation_error))
    torques, motors = charts.effort_charts[0]
    assert motors == ("Motor 1", "Motor 2", "Motor 3")
    np.testing.assert_allclose(np.array(torques.data[1:4]).T, expected.efforts[:, :3])
    for k, peak in enumerate(np.max(np.abs(expected.efforts), axis=0)):
        assert f"| {peak:.4g} {'N m' if k < 3 else 'N'} |" in charts.summary.content
    assert f"**{expected.max_position_error:.4g} mm**" in charts.summary.content
    # The motors saturate: shaded where a saturation holds (to one 1 ms sample either side),
    # blank elsewhere, on the error chart and the torque chart; listed as text.
    saturations = [e for e in expected.events if e.kind == "saturation"]
    assert saturations and {e.subject for e in saturations} <= set(motors)
    inside = np.zeros(t.size, dtype=bool)
    for e in saturations:
        inside |= (t >= e.start - 1e-3 - 1e-12) & (t <= e.end + 1e-3 + 1e-12)
    np.testing.assert_array_equal(saturated == 1.0, inside)
    assert np.all(np.isnan(saturated[~inside])) and len(others) == 2
    np.testing.assert_array_equal(torques.data[4] == 1.0, inside)
    assert np.all(np.isnan(charts.effort_charts[1][0].data[4]))  # no piston saturated
    assert np.max(np.abs(result.efforts[:, :3])) <= 150.0 + 1e-9
    for e in saturations:
        assert e.message.split(":")[0] in charts.events.content.replace("\\", "")
    assert "| yes |" in charts.summary.content


def test_the_recording_the_replay_file_and_a_perturbed_machine_run_as_in_the_core(session):
    state, panel = session.state, session.view(SimulateView)
    state.start_sampling()
    for x in (0.0, 20.0, 40.0, 60.0):
        state.set_pose(DEFAULT.reset_pose + [x, 0.0, 0.0, 0.0, 0.0, 0.0])
    state.stop_sampling()
    set_up(panel, samples=30)
    panel.motion.value = "Recording"
    assert run(panel)
    traj = from_samples(state.recording.times, state.recording.poses, 30)
    expected = Simulation(DEFAULT, state.massprops, traj).run()
    np.testing.assert_array_equal(state.simulation.result.poses, expected.poses)
    # The same samples saved and opened in the Replay tab.
    data = parse_ikd(state.ikd_bytes().decode())
    state.open_replay("recorded.ikd", data)
    panel.motion.value = "Replay file"
    assert run(panel)
    traj = from_samples(data.times - data.times[0], data.poses, 30)
    expected = Simulation(DEFAULT, state.massprops, traj).run()
    np.testing.assert_array_equal(state.simulation.result.poses, expected.poses)
    assert state.simulation.label == "recorded.ikd, computed-torque"
    design = perturbed(DEFAULT, 5)
    state.set_design(design)
    set_up(panel, spec="sine:roll:2:2:0.3", samples=61)
    assert run(panel)
    expected = core_result(design, state.massprops, spec="sine:roll:2:2:0.3", samples=61)
    result = state.simulation.result
    np.testing.assert_array_equal(result.poses, expected.poses)
    np.testing.assert_array_equal(result.efforts, expected.efforts)


def test_cancel_stops_a_run_and_keeps_the_previous_result(session):
    panel = session.view(SimulateView)
    set_up(panel, spec="rest:0.2", samples=21)
    assert run(panel)
    previous = session.state.simulation.result
    set_up(panel, spec="rest:60", samples=201)
    press(panel.run_button)
    assert not panel.cancel_button.disabled
    wait_for(lambda: 0.0 < panel.progress.value < 100.0, timeout=30, what="some progress")
    press(panel.cancel_button)
    assert not panel.job.busy and not panel.progress.visible
    assert "**Cancelled**" in panel.status.content
    # The job stops stepping at its next chunk and gives back MuJoCo's turn.
    wait(MUJOCO, timeout=10, what="the cancelled run to stop")
    assert session.state.simulation.result is previous
    assert session.state.log[-1].endswith("Simulation of rest:60, computed-torque cancelled")


def test_one_simulation_runs_at_a_time_and_a_waiting_run_says_so(session, monkeypatch):
    stepping, overlaps = [0], []
    guard = threading.Lock()

    class Counted(Simulation):
        def step(self, samples=250):
            with guard:
                stepping[0] += 1
                overlaps.append(stepping[0])
            try:
                return super().step(samples)
            finally:
                with guard:
                    stepping[0] -= 1

    monkeypatch.setattr(simulate_module, "Simulation", Counted)
    panel = session.view(SimulateView)
    set_up(panel, spec="rest:0.6", samples=31)
    # While another holds the turn, a run waits (and says so).
    with MUJOCO.hold():
        press(panel.run_button)
        wait_for(lambda: WAITING in panel.status.content, what="the waiting notice")
        assert panel.job.busy and panel.state.simulation.result is None
        # A waiting run can be cancelled: it never runs.
        press(panel.cancel_button)
    wait(MUJOCO, timeout=20, what="the turn")
    assert panel.state.simulation.result is None and not overlaps
    # Another session's simulation (the same job function, on a thread of its own) and
    # this one, started together, never step at the same time.
    with session.state.lock:
        request = panel.make_request()
    other = threading.Thread(target=simulate_module.simulate, args=(request, lambda d, t: None))
    other.start()
    press(panel.run_button)
    other.join(timeout=60)
    wait(panel.job, timeout=60, what="the simulation")
    assert max(overlaps) == 1 and len(overlaps) >= 6
    assert panel.state.simulation.result is not None


def test_bad_input_is_refused_with_a_message_and_the_previous_result_kept(session):
    panel = session.view(SimulateView)
    set_up(panel, spec="rest:0.2", samples=21)
    assert run(panel)
    previous = session.state.simulation.result
    with pytest.raises(ValueError) as bad_spec:
        parse_spec("circle:abc:2", DEFAULT, 21)
    traj, _ = parse_spec("quintic:0,0,3500,0,0,0:0.5", DEFAULT, 21)
    with pytest.raises(ValueError) as unreachable:
        Simulation(DEFAULT, session.state.massprops, traj)
    cases = [
        ({"spec": "circle:abc:2"}, str(bad_spec.value)),
        ({"spec": "quintic:0,0,3500,0,0,0:0.5"}, str(unreachable.value)),
        ({"spec": "file:/etc/passwd"}, "file: and csv: specs read files on the server"),
        ({"spec": "rest:61"}, "at most 60 s"),
        ({"samples": MAX_SAMPLES + 1}, f"at most {MAX_SAMPLES:,}"),
        ({"max_torque": -1.0}, "Max torque (N m) must be at least 0"),
        ({"position_noise": (-0.1, 0.0)}, "Position noise (deg, mm) must be finite and at least 0"),
        ({"kp": -5.0}, "kp must be finite, >= 0 and at most 1e+12, got -5.0"),
    ]
    for change, message in cases:
        set_up(panel, **{"spec": "rest:0.2", "samples": 21, **change})
        assert not run(panel)
        assert message in panel.status.content.replace("\\", ""), change
        assert message in session.state.log[-1] and "Simulation not run" in session.state.log[-1]
        assert session.state.simulation.result is previous
        panel.kp.value, panel.max_torque.value, panel.position_noise.value = 900.0, 0.0, (0.0, 0.0)
    # A load the MuJoCo model cannot take (the thesis's point rod masses).
    typed(session, session.view(DynamicsView).mass_handles["rod_mass"], 2.0)
    set_up(panel, spec="rest:0.2", samples=21)
    assert not run(panel)
    assert "rod_mass must be zero in a MuJoCo model" in session.state.log[-1]
    assert session.state.simulation.result is previous
    # The recording: at least two samples; the Replay tab's file: one must be open.
    panel.motion.value = "Recording"
    assert not panel.spec.visible
    assert not run(panel)
    assert "the recording holds 0 sample(s)" in session.state.log[-1]
    panel.motion.value = "Replay file"
    assert not run(panel)
    assert "no file is open" in session.state.log[-1]


# ------------------------------------------------------------------ export


def test_export_downloads_a_model_that_loads_in_mujoco(session, recorded):
    panel = session.view(SimulateView)
    panel.max_torque.value, panel.max_force.value = 400.0, 0.0
    press(panel.export_button)
    name, data = recorded.downloads[-1]
    assert name == "hybridpm-1000-1500-2000.xml"
    model = mujoco.MjModel.from_xml_string(data.decode("utf-8"))
    names = [model.actuator(i).name for i in range(model.nu)]
    assert names == ["motor1", "motor2", "motor3", "piston1", "piston2", "piston3"]
    np.testing.assert_allclose(model.actuator_forcerange[:3], [[-400.0, 400.0]] * 3)
    assert not model.actuator_forcelimited[3:].any()
    # The moving mass is the session's load.
    platform = model.body("platform").id
    assert model.body_mass[platform] == pytest.approx(session.state.massprops.moving.mass)
    assert name in session.state.log[-1]
    # A load the model cannot take: a message, no download.
    typed(session, session.view(DynamicsView).mass_handles["rod_mass"], 1.0)
    press(panel.export_button)
    assert len(recorded.downloads) == 1
    assert "MuJoCo model not exported" in session.state.log[-1]


# ------------------------------------------------------------------ playback


@pytest.fixture
def clocked(viser_server, recorded):
    """A session whose timer thread runs on a clock moved by hand, and that clock."""
    clock = FakeClock()
    s = Scheduler(clock=clock)
    surface = Surface(
        viser_server.gui,
        viser_server.scene,
        viser_server.atomic,
        lambda *args: recorded.notices.append(args),
        lambda name, data: recorded.downloads.append((name, data)),
    )
    session = Session(surface, s, seed=0)
    yield session, clock, s
    session.close()
    s.stop()


def advance(clock, scheduler, seconds: float) -> None:
    """Move the clock and wake the timer thread, which runs the frames now due."""
    clock.now += seconds
    scheduler.call_later(0.0, lambda: None)


def test_playback_shows_the_simulated_pose_and_the_commanded_ghost_at_the_players_times(clocked):
    session, clock, scheduler = clocked
    state = session.state
    result = core_result(
        DEFAULT, state.massprops, spec="circle:300:1", samples=101, max_torque=300.0
    )
    with state.changing():
        state.simulation.open(result, DEFAULT, "circle:300:1, computed-torque")
    watch = session.view(SimulationWatchView)
    scene = session.view(SceneView).mechanism
    assert not watch.play_button.disabled and watch.time_slider.max == pytest.approx(1.0)
    watch.speed.value = "0.5x"
    press(watch.play_button)
    player = state.simulation.player
    assert player.running and not watch.pause_button.disabled
    shown = []
    for step in range(1, 6):
        advance(clock, scheduler, 0.1)
        # The player asks for t = 0.5 x the seconds elapsed: the last sample at or before it.
        t = 0.5 * 0.1 * step
        wait_for(lambda t=t: abs(state.simulation.time - t) < 1e-9, what=f"the frame at {t} s")
        with state.lock:  # no frame runs meanwhile
            asked = state.simulation.time
            i = int(np.nonzero(result.times <= asked)[0][-1])
            np.testing.assert_array_equal(state.pose, result.poses[i])
            assert_frame_at(scene.platform, result.poses[i])
            commanded = result.commanded[i]
            assert_frame_at(watch.ghost.frame, commanded)
            tops = commanded[:3] + DEFAULT.platform_points @ rotation(commanded).T
            np.testing.assert_allclose(watch.ghost.legs.points[:, 1], tops, atol=1e-3)
            np.testing.assert_allclose(
                watch.ghost.legs.points[:, 0], DEFAULT.base_points, atol=1e-3
            )
            assert watch.time_slider.value == pytest.approx(t)
        shown.append(i)
    assert shown == sorted(shown) and len(set(shown)) == 5 and shown[-1] >= 249
    # Real time from here: the end is reached and the playback stops there.
    watch.speed.value = "1x (real time)"
    advance(clock, scheduler, 1.0)
    wait_for(lambda: not player.running, what="the end")
    np.testing.assert_array_equal(state.pose, result.poses[-1])
    assert state.log[-1].endswith("Simulation playback finished")
    assert not watch.play_button.disabled and watch.pause_button.disabled
    # The time slider seeks.
    watch.time_slider.value = 0.42
    i = int(np.nonzero(result.times <= 0.42)[0][-1])
    np.testing.assert_array_equal(state.pose, result.poses[i])
    assert_frame_at(watch.ghost.frame, result.commanded[i])


def test_a_pose_moved_otherwise_pauses_the_playback_and_hides_the_ghost(session):
    state, watch = session.state, session.view(SimulationWatchView)
    result = core_result(DEFAULT, state.massprops, spec="rest:2", samples=11)
    state.simulation.open(result, DEFAULT, "rest:2")
    assert watch.ghost.pose is not None and watch.ghost.frame.visible
    press(watch.play_button)
    assert state.simulation.playing
    state.set_pose(DEFAULT.reset_pose + [0.0, 100.0, 0.0, 0.0, 0.0, 0.0])
    assert not state.simulation.playing and watch.ghost.pose is None
    assert not watch.ghost.frame.visible
    assert state.log[-1].endswith("Simulation playback paused (the pose was changed)")
    # Playback stops the demonstration; the demonstration pauses the playback.
    state.start_demo()
    press(watch.play_button)
    assert state.simulation.playing and not state.demo_running
    assert "Stop demonstration (simulation playback)" in " ".join(state.log)
    state.start_demo()
    assert state.demo_running and not state.simulation.playing
    state.stop_demo()
    # The ghost can be hidden by hand.
    watch.time_slider.value = 1.0
    assert watch.ghost.pose is not None
    watch.show_ghost.value = False
    assert watch.ghost.pose is None
    watch.show_ghost.value = True
    # Another construction: the result cannot be played; its charts stay.
    state.change_construction("stroke", 2100.0)
    assert watch.play_button.disabled and watch.time_slider.disabled
    assert "another construction" in watch.info.content
    assert watch.ghost.pose is None
    press(watch.play_button)
    assert not state.simulation.playing
