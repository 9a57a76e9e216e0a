"""The tolerance study in the app without a browser: the core's study on the same samples,
bad inputs refused with the previous results kept, and a large study on the server's
shared engine with the same result."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sessions import wait
from support import DEFAULT, perturbed

from app.views import tolerance as tolerance_view
from app.views.tolerance import ToleranceView, shares_by_kind
from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.analysis.tolerance import tolerance_study, tolerance_vector
from hybridpm.model.toolframe import ToolFrame

MACHINE = perturbed(DEFAULT, 3)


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
