"""The Optimise tab of the Design mode without a browser, on a serial engine: a run through
the view against the core's ``optimize`` on the same task and seed, progress, cancel, the
line of a shared engine, bad task files, a task built from the session (its poses rebuilt
here from the recording and the box), and a picked design applied and replayed to its
worst pose (found here from the core's conditioning)."""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from browser import wait_for
from sessions import wait
from support import DEFAULT

from app.server import HybridApp
from app.shared import Shared
from app.state.motions import TASK_POSE_SECONDS, TaskMotion
from app.text import plain
from app.views.construction import ConstructionView
from app.views.design import DesignView
from app.views.design_front import Run, status_text
from hybridpm import conditioning
from hybridpm.engine import Cancelled, Engine
from hybridpm.optimize import load_task, optimize, task_from_poses

SMALLEST = Path(__file__).resolve().parents[2] / "assets" / "tasks" / "smallest.json"
#: A small search: 8 designs in one block per generation.
POPULATION, GENERATIONS, SEED = 8, 2, 3
#: Generations of a run that is cancelled long before its end.
LONG = 400


@pytest.fixture(scope="module")
def core():
    """The core's result for the smallest task with the small search, on its own engine."""
    task = load_task(SMALLEST).with_search(POPULATION, GENERATIONS, SEED)
    with Engine(workers=1) as engine:
        return optimize(task, engine=engine)


def start(view: DesignView, population=POPULATION, generations=GENERATIONS, seed=SEED) -> bool:
    view.population.value, view.generations.value, view.seed.value = population, generations, seed
    return view.start()


def finish(view: DesignView):
    wait(view.job, timeout=30, what="the optimisation")
    return view.result


def open_smallest(view: DesignView) -> None:
    assert view.open_file("smallest.json", SMALLEST.read_bytes())


def same_front(a, b) -> None:
    assert [f.design for f in a.front] == [f.design for f in b.front]
    assert [f.objectives for f in a.front] == [f.objectives for f in b.front]


def test_a_run_waiting_for_its_first_generation_says_whether_the_kernels_compile():
    task = load_task(SMALLEST)
    waiting = [Run(task, kernels_cached=cached, phase="running") for cached in (True, False)]
    assert status_text(waiting[0]) == "Preparing the search."
    assert "compiling the evaluation kernels first" in status_text(waiting[1])


def test_a_run_through_the_view_gives_the_cores_front_and_reaches_100(session, shared, core):
    view = session.view(DesignView)
    assert view.run_button.disabled and not shared.engine.started  # nothing starts early
    open_smallest(view)
    assert not view.run_button.disabled
    assert start(view)
    assert view.run_button.disabled and not view.cancel_button.disabled
    result = finish(view)
    same_front(result, core)
    assert result.evaluations == core.evaluations == POPULATION * GENERATIONS
    # Progress came through the job to the end: the bar, the line and the last report.
    assert view.shown_fraction == 1.0 and view.progress.value == 100.0
    latest = view.run.latest
    assert latest.evaluations == latest.total == POPULATION * GENERATIONS
    assert latest.generation == GENERATIONS
    assert view.status.content.startswith("**Finished**")
    assert f"front: {len(core.front)} designs" in view.status.content
    assert not view.run_button.disabled and view.cancel_button.disabled
    # The chart is the front sorted by x; the dropdown lists every design's values.
    xs, ys = core.chart("footprint", "conditioning")
    order = np.argsort(xs)
    np.testing.assert_array_equal(view.chart.data[0], xs[order])
    np.testing.assert_array_equal(view.chart.data[1], ys[order])
    assert not view.x_axis.visible  # two objectives: nothing to choose
    assert len(view.pick.options) == len(core.front)
    for i, (option, f) in enumerate(zip(view.pick.options, core.front, strict=True)):
        assert option.startswith(f"{i + 1}: ")
        assert f"{f.objectives['footprint']:.4g} mm" in option
        assert f"{f.objectives['conditioning']:.4g}" in option
    # The picked design is marked alone on the chart.
    view.pick.value = view.pick.options[-1]
    mark = view.chart.data[2]
    assert np.count_nonzero(np.isfinite(mark)) == 1
    assert mark[np.isfinite(mark)][0] == core.front[-1].objectives["conditioning"]
    assert shared.engine.started and len(shared.made) == 1


def test_cancel_stops_the_run_and_shows_the_last_generations_front(session):
    view = session.view(DesignView)
    open_smallest(view)
    assert start(view, generations=LONG)
    wait_for(
        lambda: view.run.latest is not None and view.run.latest.generation >= 2,
        what="two generations",
    )
    view.cancel()
    assert view.cancel_button.disabled
    result = finish(view)
    assert result.cancelled and 0 < result.evaluations < POPULATION * LONG
    assert view.shown_fraction < 1.0
    assert view.status.content.startswith("**Cancelled**")
    # The front of the finished generations is the one a run of that many gives.
    done = result.evaluations // POPULATION
    assert result.evaluations == done * POPULATION
    with Engine(workers=1) as engine:
        short = optimize(load_task(SMALLEST).with_search(POPULATION, done, SEED), engine=engine)
    same_front(result, short)
    assert len(view.pick.options) == len(short.front) and not view.apply_button.disabled


def test_runs_of_two_sessions_take_turns_on_one_engine(make_session, shared, core):
    first, second = make_session().view(DesignView), make_session().view(DesignView)
    open_smallest(first)
    open_smallest(second)
    assert start(first, generations=LONG)
    wait_for(lambda: first.run.phase == "running", what="the first run")
    # A run started meanwhile waits in line, and may leave it having evaluated nothing.
    assert start(second)
    wait_for(lambda: "Waiting in line: 1 optimisation ahead" in second.status.content)
    second.cancel()
    wait(second.job, timeout=20, what="the second run to leave the line")
    assert second.result is None and second.status.content.startswith("Cancelled while waiting")
    assert first.job.busy
    # Once the first run ends, the next in line runs, to the same front as on its own.
    assert start(second)
    wait_for(lambda: second.run.ahead == 1, what="the second run in line again")
    assert second.run.latest is None
    first.cancel()
    same_front(finish(second), core)
    assert finish(first).cancelled
    assert len(shared.made) == 1  # one engine, started once, for both


def test_the_shared_engine_is_closed_with_the_server_and_refuses_runs_after():
    closed = []

    class Serial(Engine):
        def close(self) -> None:
            closed.append(self)
            super().close()

    app = HybridApp(port=0, shared=Shared(lambda: Serial(workers=1)))
    try:
        with app.shared.engine.turn(lambda: False) as engine:
            assert engine.serial
        with app.shared.engine.turn(lambda: False) as again:
            assert again is engine
    finally:
        app.stop()
    assert closed == [engine]
    with pytest.raises(RuntimeError, match="stopping"):
        with app.shared.engine.turn(lambda: False):
            pass
    # A run that leaves the line is told so by the engine's own Cancelled.
    shared = Shared(lambda: Serial(workers=1))
    with shared.engine.turn(lambda: False):
        with pytest.raises(Cancelled):
            with shared.engine.turn(lambda: True):
                pass
    shared.close()


GOOD = json.loads(SMALLEST.read_text())


#: Bad task files and the start of the message that names the field.
BAD_FILES = [
    (b'{"poses": [[0, 0, 2000, 0, 0, 0]', "task: not valid JSON"),
    (b"\xff\xfe{}", "task: not UTF-8"),
    (
        json.dumps({**GOOD, "requirements": {"min_conditioning": "0.05"}}),
        "requirements.min_conditioning",
    ),
    (json.dumps({k: v for k, v in GOOD.items() if k != "variables"}), "variables"),
    (json.dumps({**GOOD, "poses": []}), "poses"),
    (json.dumps({**GOOD, "variables": {"inner_radius": [900, 500]}}), "variables.inner_radius"),
    (json.dumps({**GOOD, "units": {"length": "m"}}), "units.length"),
    (json.dumps({**GOOD, "recording": "flight.ikd"}), "recording: an uploaded task cannot"),
    (json.dumps({**GOOD, "trajectory": "csv:/etc/passwd"}), "trajectory: an uploaded task"),
]


def test_a_bad_task_file_names_the_field_and_keeps_the_task(session, recorded):
    view = session.view(DesignView)
    open_smallest(view)
    task = view.task
    for content, field in BAD_FILES:
        data = content.encode() if isinstance(content, str) else content
        assert not view.open_file("bad.json", data), field
        title, text, color = recorded.notices[-1]
        assert (title, color) == ("Invalid task file", "red"), field
        assert text.startswith(f"bad.json: {field}"), (field, text)
        assert view.task is task


def test_a_file_name_is_shown_as_text(session):
    view = session.view(DesignView)
    name = "<img src=x onerror=alert(1)>{x}.json"
    assert view.open_file(name, SMALLEST.read_bytes())
    content = view.summary.content
    assert plain(name) in content
    assert re.search(r"(?<!\\)[<>{}]", content) is None  # every one escaped


def test_a_task_built_from_the_session_holds_the_recording_and_the_box(session):
    state, view = session.state, session.view(DesignView)
    builder = view.builder
    # With neither samples nor a box there is nothing to build.
    builder.use_box.value = False
    assert not view.build_task() and view.task is None
    assert "recording: the Record tab holds 0 sample(s)" in state.log[-1]
    builder.use_box.value = True
    state.start_sampling()
    recorded_poses = []
    for k in range(5):
        pose = np.array(
            [20.0 * k, -10.0 * k, 1900.0, math.radians(k), math.radians(-0.5 * k), math.radians(3)]
        )
        state.set_pose(pose)
        recorded_poses.append(pose)
    state.stop_sampling()
    builder.box.size.value, builder.box.points.value = 200.0, 51
    assert not view.build_task() and view.task is None
    assert "Points per axis must be a whole number in 1..50, got 51" in state.log[-1]
    builder.box.points.value = 2
    assert view.build_task()
    task = view.task
    assert [name for name, _, _ in task.sources] == ["recording", "workspace"]
    np.testing.assert_allclose(task.poses[:5], recorded_poses, atol=1e-9)
    # The box: the corners of a 200 mm cube about the position, at the orientation.
    here = state.pose
    corners = np.array(list(itertools.product(*[(c - 100.0, c + 100.0) for c in here[:3]])))
    np.testing.assert_allclose(task.poses[5:, :3], corners, atol=1e-9)
    np.testing.assert_allclose(task.poses[5:, 3:], np.tile(here[3:], (8, 1)), atol=1e-12)
    assert dict(task.variables) == {
        "inner_radius": (500.0, 1500.0),
        "outer_radius": (750.0, 2250.0),
    }
    assert task.fixed == {"stroke": DEFAULT.stroke}
    assert task.objectives == ("footprint", "conditioning")
    assert task.requirements.min_conditioning == 0.05
    assert task.load.mass == state.load.platform_mass
    # The built task is the one the core builds from the same inputs.
    direct = task_from_poses(
        np.array(recorded_poses),
        {"inner_radius": [500, 1500], "outer_radius": [750, 2250]},
        ["footprint", "conditioning"],
        times=state.recording.times,
        workspace={
            "center": list(here[:3]),
            "size": 200,
            "points": 2,
            "orientations": [list(np.degrees(here[3:]))],
        },
    )
    np.testing.assert_allclose(task.poses, direct.poses, atol=1e-9)


def test_a_single_objective_shows_the_best_design_and_the_best_value_over_the_run(session):
    view = session.view(DesignView)
    data = {**GOOD, "objectives": ["conditioning"]}
    assert view.open_file("one.json", json.dumps(data).encode())
    assert start(view, generations=3)
    result = finish(view)
    assert len(result.front) == 1 and view.pick.options[0].startswith("1: conditioning")
    evaluations, best, mark = view.chart.data
    # Every report of the run, then the result: its best design among every one evaluated.
    reports = [e for e, _ in view.run.history if e < result.evaluations]
    np.testing.assert_array_equal(evaluations, reports + [result.evaluations])
    assert np.all(np.diff(evaluations) > 0)
    finite = best[np.isfinite(best)]
    assert np.all(np.diff(finite) >= 0)  # maximised: the best so far never falls
    assert best[-1] == mark[-1] == result.front[0].objectives["conditioning"]
    assert np.count_nonzero(np.isfinite(mark)) == 1
    with Engine(workers=1) as engine:
        core = optimize(load_task(data).with_search(POPULATION, 3, SEED), engine=engine)
    same_front(result, core)


def test_apply_sets_the_design_and_the_replay_ends_at_the_worst_pose(session, core):
    state, view = session.state, session.view(DesignView)
    open_smallest(view)
    start(view)
    result = finish(view)
    view.pick.value = view.pick.options[-1]
    chosen, task = result.front[-1], result.task
    # Its worst pose, from the core: the worst-conditioned task pose.
    worst = int(np.argmin(conditioning(chosen.design, task.poses)[0]))
    assert chosen.worst_pose == worst
    shown = []
    state.subscribe(
        "pose", lambda c: shown.append(state.pose.copy()) if c.source == "task" else None
    )
    view.apply()
    assert state.design == chosen.design
    boxes = session.view(ConstructionView).boxes
    assert boxes["inner_radius"].value == chosen.design.inner_radius
    assert boxes["outer_radius"].value == chosen.design.outer_radius
    assert state.task_playing
    wait_for(lambda: not state.task_playing, timeout=10, what="the task replay")
    np.testing.assert_array_equal(state.pose, task.poses[worst])
    np.testing.assert_array_equal(shown[0], task.poses[0])
    assert any(np.array_equal(p, task.poses[1]) for p in shown)
    assert state.log[-1].endswith(f"finished; showing pose {worst}")
    # Show worst pose jumps there at once; a user's move stops a replay.
    state.set_pose(state.design.reset_pose)
    view.show_worst()
    np.testing.assert_array_equal(state.pose, task.poses[worst])
    view.apply()
    state.set_pose(state.design.reset_pose)
    assert not state.task_playing and state.log[-1].endswith(
        "Task replay stopped (the pose was changed)"
    )


def test_the_replay_time_line_keeps_the_motions_times_and_paces_the_other_poses():
    poses = np.array([[0, 0, 2000, 0, 0, 0], [100, 0, 2000, 0, 0, 0], [0, 100, 2000, 0, 0, 0]])
    times = np.array([0.0, 0.5, 2.0])
    task = task_from_poses(
        poses,
        {"inner_radius": [500, 1500]},
        ["footprint"],
        times=times,
        workspace={"center": [0, 0, 2000], "size": 100, "points": 2},
    )
    motion = TaskMotion(task, end=4)
    # The recording at its own times, then the 8 box corners a fixed step apart, from one
    # recorded step (the mean) after the recording's end.
    step = TASK_POSE_SECONDS
    expected = np.concatenate([times, 2.0 + 1.0 + step * np.arange(8)])
    np.testing.assert_allclose(motion.times, expected)
    assert motion.index_at(-1.0) == 0 and motion.index_at(0.6) == 1
    assert motion.index_at(1e9) == motion.last == 10
    with pytest.raises(ValueError, match="pose index 11"):
        TaskMotion(task, end=11)
