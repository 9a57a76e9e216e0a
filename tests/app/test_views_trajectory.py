"""Trajectory CSVs in the app without a browser: checked as the core checks them and played,
and the setpoints of every source against the core's; bad input named, the state kept."""

from __future__ import annotations

import math

import numpy as np
from sessions import wait
from support import DEFAULT

from app.views.replay import ReplayView
from app.views.trajectory import MAX_LINES, TrajectoryView
from hybridpm.analysis.trajectory_check import check_trajectory
from hybridpm.io.trajectorycsv import (
    format_setpoints,
    format_trajectory_csv,
    parse_trajectory_csv,
)
from hybridpm.kinematics.setpoints import setpoints
from hybridpm.kinematics.trajectory import from_samples
from hybridpm.model.toolframe import (
    ToolFrame,
    commands_from_platform,
    platform_from_commands,
)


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
