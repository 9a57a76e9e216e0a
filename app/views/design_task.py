"""Where the Optimise tab's task comes from: an uploaded task file, or one built from the
session (the Record tab's samples and a workspace box about the current pose).

A task file is read by :func:`hybridpm.optimize.load_task` (schema in ``docs/optimize.md``),
except that an uploaded task may not name files (``recording`` paths, ``file:`` and
``csv:`` trajectories): they would be read on the server, not on the uploader's machine.
The built task goes through :func:`hybridpm.optimize.task_from_poses`, checked like a file.
"""

from __future__ import annotations

import json

import numpy as np

from hybridpm.model.units import pose_to_display
from hybridpm.optimize import OBJECTIVES, Task, TaskError, load_task, task_from_poses
from hybridpm.optimize.task import DESIGN_VARIABLES, MAX_GRID_POINTS

from ..state.session import SessionState
from .box import BoxInputs

#: Largest task file accepted (bytes).
MAX_BYTES = 5 * 2**20
#: Most recorded samples a built task takes; a longer recording is resampled to this many.
MAX_RECORDED = 2000
#: Defaults of the built task: a cube of this size (mm) with this many points per axis,
#: these variables and objectives, and this least inverse condition number.
DEFAULT_BOX = 300.0
DEFAULT_POINTS = 3
DEFAULT_VARIABLES = ("inner_radius", "outer_radius")
DEFAULT_OBJECTIVES = ("footprint", "conditioning")
DEFAULT_MIN_CONDITIONING = 0.05
#: Bounds offered for a variable: these factors of the construction's value when the tab
#: is built.
BOUND_FACTORS = (0.5, 1.5)
VARIABLE_LABELS = {
    "inner_radius": "Inner radius",
    "outer_radius": "Outer radius",
    "stroke": "Max stroke",
    "platform_inner_radius": "Platform inner radius",
    "platform_outer_radius": "Platform outer radius",
}
#: The Design attribute that holds each variable's value (the platform radii follow the
#: base radii when the design gives none).
_ATTRIBUTES = {
    "inner_radius": "inner_radius",
    "outer_radius": "outer_radius",
    "stroke": "stroke",
    "platform_inner_radius": "platform_inner",
    "platform_outer_radius": "platform_outer",
}
#: Trajectory kinds that read a file.
_FILE_KINDS = ("file", "csv")


def read_task_file(content: bytes) -> Task:
    """The task in the bytes of an uploaded JSON file; TaskError names the field at fault
    (also for files it names, which an uploaded task may not read)."""
    if len(content) > MAX_BYTES:
        raise TaskError(
            f"task: {len(content) / 2**20:.1f} MB, more than the {MAX_BYTES // 2**20} MB accepted"
        )
    try:
        data = json.loads(content)
    except ValueError:
        data = None  # the core says what is wrong with it
    if isinstance(data, dict):
        if isinstance(data.get("recording"), str):
            raise TaskError(
                "recording: an uploaded task cannot name a file (it would be read on the "
                'server); give the samples inline as {"times": [...], "poses": [...]}'
            )
        trajectory = data.get("trajectory")
        if isinstance(trajectory, str) and trajectory.partition(":")[0] in _FILE_KINDS:
            raise TaskError(
                "trajectory: an uploaded task cannot name a file (it would be read on the "
                "server); use a generated motion such as circle:300:2"
            )
    return load_task(bytes(content))


def describe_task(task: Task) -> list[str]:
    """Markdown lines (no user text) summing up a task: poses by part, variables, fixed
    parameters, objectives and requirements."""
    parts = ", ".join(f"{stop - start} from {name}" for name, start, stop in task.sources)
    bounds = ", ".join(f"{n} {lo:g} .. {hi:g}" for n, (lo, hi) in task.variables.items())
    fixed = ", ".join(f"{n} {v:g}" for n, v in task.fixed.items())
    objectives = ", ".join(
        f"{OBJECTIVES[n].label} ({OBJECTIVES[n].direction})" for n in task.objectives
    )
    lines = [
        f"**Poses**: {len(task.poses):,} ({parts})",
        f"**Variables** (mm): {bounds}",
        f"**Fixed** (mm): {fixed}" if fixed else "",
        f"**Objectives**: {objectives}",
        f"**Least inverse condition number**: {task.requirements.min_conditioning:g}",
    ]
    return [line for line in lines if line]


class TaskBuilder:
    """The inputs of a task built from the session, in the folder it is built in.

    Variables are ticked with their bounds (mm); the others stay at the construction's
    values.  The workspace box is a grid about the current position at the current
    orientation; the load is the Dynamics tab's.
    """

    def __init__(self, gui, state: SessionState):
        self.state = state
        design = state.design
        self.use_recording = gui.add_checkbox(
            "Use the recording",
            True,
            hint="the Record tab's samples, a timed motion (skipped when fewer than 2)",
        )
        self.use_box = gui.add_checkbox(
            "Workspace box", True, hint="a grid about the current position, current orientation"
        )
        self.box = BoxInputs(
            gui, DEFAULT_BOX, DEFAULT_POINTS, MAX_GRID_POINTS, hint="grid points along each edge"
        )
        self.min_conditioning = gui.add_number(
            "Least conditioning",
            DEFAULT_MIN_CONDITIONING,
            min=0.0,
            max=1.0,
            step=0.01,
            hint="inverse condition number required at every pose (0 to 1)",
        )
        with gui.add_folder("Design variables", expand_by_default=False):
            self.variables = {}
            for name in DESIGN_VARIABLES:
                value = float(getattr(design, _ATTRIBUTES[name]))
                label = VARIABLE_LABELS[name]
                tick = gui.add_checkbox(f"Vary {label.lower()}", name in DEFAULT_VARIABLES)
                bounds = gui.add_vector2(
                    f"{label} bounds (mm)",
                    tuple(round(f * value) for f in BOUND_FACTORS),
                    step=1.0,
                    hint="low, high",
                )
                self.variables[name] = (tick, bounds)
        with gui.add_folder("Objectives", expand_by_default=False):
            self.objectives = {
                name: gui.add_checkbox(
                    f"{o.label.capitalize()} ({o.direction}{', ' + o.unit if o.unit else ''})",
                    name in DEFAULT_OBJECTIVES,
                )
                for name, o in OBJECTIVES.items()
            }

    def task(self) -> tuple[Task, list[str]]:
        """The task of the inputs and notes about it; TaskError names what is wrong."""
        state, notes = self.state, []
        design = state.design
        variables = {
            name: [float(v) for v in bounds.value]
            for name, (tick, bounds) in self.variables.items()
            if tick.value
        }
        fixed = {
            name: float(getattr(design, name))
            for name in DESIGN_VARIABLES
            if name not in variables and getattr(design, name) is not None
        }
        objectives = [name for name, tick in self.objectives.items() if tick.value]
        recording = state.recording
        use_recording = bool(self.use_recording.value)
        if use_recording and len(recording) < 2:
            if not self.use_box.value:
                raise TaskError(
                    f"recording: the Record tab holds {len(recording)} sample(s); record at "
                    "least 2 (Sample data) or tick Workspace box"
                )
            notes.append(f"The recording was skipped: it holds {len(recording)} sample(s).")
            use_recording = False
        sections = {
            "requirements": {"min_conditioning": float(self.min_conditioning.value)},
            "load": self._load(),
            "fixed": fixed,
            "name": "session task",
        }
        poses, times = np.zeros((0, 6)), None
        if use_recording:
            poses, times = recording.poses, recording.times
            if len(recording) > MAX_RECORDED:
                sections["samples"] = MAX_RECORDED
                notes.append(
                    f"The recording ({len(recording):,} samples) was resampled to "
                    f"{MAX_RECORDED:,} samples."
                )
        workspace = self._workspace() if self.use_box.value else None
        task = task_from_poses(
            poses, variables, objectives, times=times, workspace=workspace, **sections
        )
        if not design.is_nominal:
            notes.append(
                "The construction's own leg geometry is not part of the task: its designs "
                "are the thesis's, from the radii and the stroke."
            )
        return task, notes

    def _workspace(self) -> dict:
        shown = pose_to_display(self.state.pose)
        size, points = self.box.values()
        return {
            "center": [float(v) for v in shown[:3]],
            "size": size,
            "points": points,
            "orientations": [[float(v) for v in shown[3:]]],
        }

    def _load(self) -> dict:
        load = self.state.load
        return {
            "mass": load.platform_mass,
            "payload": load.payload_mass,
            "payload_offset": [float(v) for v in load.payload_offset],
            "motor_inertia": load.motor_inertia,
            "rod_mass": load.rod_mass,
        }
