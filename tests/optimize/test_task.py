"""Task files: the smallest one as written, the pose sources, and clear errors."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from support import DEFAULT

from hybridpm.analysis.orientation import tilt_poses
from hybridpm.io.ikd import sample_rows, write_ikd
from hybridpm.kinematics.inverse import inverse_kinematics
from hybridpm.kinematics.trajectory import circle
from hybridpm.model.pose import rotation_matrix
from hybridpm.optimize import TaskError, load_task, task_from_poses

ASSETS = Path(__file__).resolve().parents[2] / "assets" / "tasks"
SMALLEST = json.loads((ASSETS / "smallest.json").read_text())


def test_the_smallest_task_file_works_as_written():
    task = load_task(ASSETS / "smallest.json")
    np.testing.assert_allclose(task.poses[1], [300, -200, 1800, *np.radians([10, -5, 20])])
    assert task.variables == {"inner_radius": (500.0, 1500.0), "outer_radius": (800.0, 2500.0)}
    assert task.fixed == {"stroke": 2000.0}
    assert task.objectives == ("footprint", "conditioning")
    assert task.requirements.min_conditioning == 0.05
    d = task.design([900.0, 1600.0])
    assert (d.inner_radius, d.outer_radius, d.stroke, d.platform_outer) == (900, 1600, 2000, 1600)
    assert load_task(json.dumps(SMALLEST).encode()).objectives == task.objectives
    # The documented defaults of the stiffness inputs (docs/optimize.md).
    assert (task.motor_stiffness, task.piston_stiffness) == (4e8, 1e8)
    assert task.requirements.min_stiffness == 0.0
    given = load_task(
        {**SMALLEST, "stiffness": {"motor": 2e8}, "requirements": {"min_stiffness": 5}}
    )
    assert (given.motor_stiffness, given.piston_stiffness) == (2e8, 1e8)
    assert given.requirements.min_stiffness == 5.0


def test_every_pose_source_lands_in_the_task(tmp_path):
    traj = circle(DEFAULT.reset_pose, 200.0, 2.0, 50)
    write_ikd(
        tmp_path / "rec.ikd",
        DEFAULT,
        sample_rows(traj.times, traj.poses, inverse_kinematics(DEFAULT, traj.poses)),
    )
    data = {
        **SMALLEST,
        "recording": "rec.ikd",
        "trajectory": "sine:z:100:1:1",
        "samples": 30,
        "workspace": {
            "center": [0, 0, 2000],
            "size": 600,
            "points": 2,
            "tilt": 15,
            "tilt_directions": 4,
        },
    }
    (tmp_path / "task.json").write_text(json.dumps(data))
    task = load_task(tmp_path / "task.json")  # the recording is found beside the task file
    names = [s[0] for s in task.sources]
    assert names == ["poses", "recording", "trajectory", "workspace"]
    sizes = {name: stop - start for name, start, stop in task.sources}
    assert sizes == {"poses": 2, "recording": 30, "trajectory": 30, "workspace": 8 * 5}
    assert [m.name for m in task.motions] == ["recording", "trajectory"]
    # The trajectory is about (0, 0, stroke); the recording keeps its own poses.
    start = task.motions[1].start
    np.testing.assert_allclose(task.poses[start : start + 30, 2].mean(), 2000.0, atol=20.0)
    # Workspace: cube corners, each upright and tilted 15 degrees towards 4 directions.
    ws = task.poses[slice(*dict((n, (a, b)) for n, a, b in task.sources)["workspace"])]
    assert set(np.round(ws[:, 0], 6)) == {-300.0, 300.0}
    normals = rotation_matrix(ws)[:, :, 2]
    tilt = np.degrees(np.arccos(np.clip(normals[:, 2], -1, 1)))
    assert np.allclose(sorted(set(np.round(tilt, 9))), [0.0, 15.0])
    expected = tilt_poses(np.zeros(3), np.radians([0, 90, 180, 270]), math.radians(15))[:, 3:]
    for rpy in expected:
        assert np.any(np.all(np.abs(ws[:, 3:] - rpy) < 1e-9, axis=1))


def test_a_task_built_from_a_recording_and_workspace_settings():
    traj = circle(DEFAULT.reset_pose, 200.0, 2.0, 40)
    task = task_from_poses(
        traj.poses,
        {"inner_radius": [800, 1200]},
        ["footprint", "peak_torque"],
        times=traj.times,
        workspace={"center": [0, 0, 2000], "size": [200, 200, 0], "points": 2},
        load={"mass": 100},
    )
    assert [m.name for m in task.motions] == ["recording"]
    np.testing.assert_allclose(task.poses[:40], traj.poses, atol=1e-9)
    assert len(task.poses) == 40 + 8


@pytest.mark.parametrize(
    ("change", "field", "words"),
    [
        ({"variables": None}, "variables", "required"),
        ({"objectives": None}, "objectives", "required"),
        ({"poses": None}, "poses", "no poses to reach"),
        ({"poses": []}, "poses", "non-empty"),
        ({"poses": [[0, 0, 2000, 0, 0]]}, "poses[0]", "6 numbers"),
        ({"poses": [[0, 0, "2 m", 0, 0, 0]]}, "poses[0][2]", "must be a number (mm)"),
        ({"poses": [[0, 0, 2000, 0, 0, 400]]}, "poses[0][5]", "not an angle in degrees"),
        ({"units": {"length": "m"}}, "units.length", "mm and degrees"),
        ({"requirements": {"min_conditioning": "0.05"}}, "requirements.min_conditioning", "number"),
        ({"requirements": {"max_torque": "500 Nm"}}, "requirements.max_torque", "(N m)"),
        ({"requirements": {"stiffness": 1}}, "requirements.stiffness", "unknown field"),
        ({"requirements": {"min_stiffness": -1}}, "requirements.min_stiffness", "(N/mm)"),
        ({"stiffness": {"motor": 0}}, "stiffness.motor", "positive (N m/rad)"),
        ({"stiffness": {"piston": "1e8"}}, "stiffness.piston", "number (N/m)"),
        ({"stiffness": {"rod": 1}}, "stiffness.rod", "unknown field"),
        ({"variables": {"inner_radius": [1500, 500]}}, "variables.inner_radius", "empty bounds"),
        ({"variables": {"inner_radius": [-5, 500]}}, "variables.inner_radius[0]", "positive"),
        (
            {"variables": {"inner_radius": [1500, 2000], "outer_radius": [800, 1400]}},
            "variables",
            "can never exceed",
        ),
        (
            {
                "fixed": {"stroke": 2000, "outer_radius": 900},
                "variables": {"inner_radius": [1000, 1200]},
            },
            "variables",
            "can never exceed",
        ),
        ({"objectives": ["speed"]}, "objectives[0]", "unknown objective"),
        ({"objectives": ["peak_torque"]}, "load", "required for peak_torque"),
        ({"trajectory": "spiral:3"}, "trajectory", "unknown kind"),
        ({"recording": "missing.ikd"}, "recording", "cannot read"),
        ({"workspace": {"center": [0, 0, 2000]}}, "workspace", "size"),
        ({"search": {"population": 10**6}}, "search.population", "integer from 4"),
        ({"colour": "red"}, "colour", "unknown field"),
    ],
)
def test_a_malformed_task_names_the_field(tmp_path, change, field, words):
    data = {**SMALLEST, **change}
    data = {k: v for k, v in data.items() if v is not None}
    with pytest.raises(TaskError) as info:
        load_task(data, tmp_path)
    message = str(info.value)
    assert message.startswith(field + ":") and words in message, message


def test_unreadable_and_non_json_files_are_errors(tmp_path):
    with pytest.raises(TaskError, match="cannot read"):
        load_task(tmp_path / "none.json")
    with pytest.raises(TaskError, match="not valid JSON"):
        load_task(b"{oops")
