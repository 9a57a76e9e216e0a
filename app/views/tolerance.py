"""The Tolerances tab: the pose error of machines built within manufacturing tolerances.

Tolerances by kind (base points, platform anchors, motor and piston zero offsets, motor-axis
tilts; 1 sigma for a normal distribution, the half-width for a uniform one), a sample count,
a seed and a task: the Record tab's recording, or a **workspace box**, a grid of
``Points per axis``³ positions on a cube of ``Box size`` about the current position, all at
the current orientation.  Task poses outside the limits or near a singularity are left out
(their error is not defined), and a recording longer than :data:`MAX_POSES` is thinned
evenly.  *Run* runs :func:`hybridpm.analysis.tolerance.tolerance_study` in a background
job, with progress after each chunk of task poses and *Cancel*: in this process, or for a
large study (:data:`LARGE_PAIRS`) on the server's shared engine, the dask cluster of the
design optimisation (one run at a time, the others wait in line).  With a tool frame set, the errors are those of its tool centre point.

The result shows the 95th percentile over the machines of each one's worst error over the
task and the worst sampled error (mm, deg), and which tolerance contributes most: the share
of each kind, and of the largest single parameters, in the first-order squared error.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import viser

from hybridpm.analysis.parameters import GeometryParameters
from hybridpm.analysis.tolerance import (
    BATCH_PAIRS,
    DISTRIBUTIONS,
    PERCENTILE,
    ToleranceResult,
    tolerance_study,
    tolerance_vector,
)
from hybridpm.kinematics.inverse import reachability
from hybridpm.kinematics.jacobian import conditioning
from hybridpm.model.design import Design
from hybridpm.model.pose import box_grid
from hybridpm.model.toolframe import ToolFrame

from ..shared import SharedEngine
from .box import BoxInputs
from .running import RunView

#: Most machines sampled and most task poses of one study in the app.
MAX_SAMPLES = 100_000
MAX_POSES = 1000
DEFAULT_SAMPLES = 10_000
#: Most grid points along an edge of the workspace box (11³ = 1331 poses, thinned to
#: MAX_POSES).
MAX_BOX_POINTS = 10
DEFAULT_BOX = 200.0
DEFAULT_BOX_POINTS = 4
#: Task poses below this inverse condition number are left out (near a singularity).
MIN_CONDITIONING = 1e-3
#: Studies of at least this many (task pose, machine) pairs, more than one chunk of the
#: core's, run on the server's shared engine (the optimisation's dask cluster).
LARGE_PAIRS = 2 * BATCH_PAIRS
TASKS = ("Workspace box", "Recording")
STALE = (
    "**Out of date**: the construction or the tool frame changed since this study; *Run* "
    "again for the current one."
)
#: The tolerance boxes: keyword of tolerance_vector, label, default, hint; and the kinds of
#: parameter each covers, as a name part and the label of the sensitivity table.
TOLERANCES = (
    ("base", "Base points (mm)", 0.05, "each coordinate of every U-joint centre"),
    ("platform", "Platform anchors (mm)", 0.05, "each coordinate of every spherical joint"),
    ("motor_offset", "Motor offsets (deg)", 0.01, "the zero of every motor"),
    ("piston_offset", "Piston offsets (mm)", 0.02, "the zero of every piston"),
    ("axis", "Motor axes (deg)", 0.0, "two tilts of every motor axis (0: not varied)"),
)
KINDS = (
    (".base.", "Base points"),
    (".platform.", "Platform anchors"),
    ("motor", "Motor offsets"),
    ("piston", "Piston offsets"),
    (".axis.", "Motor axes"),
)
#: Single parameters listed beside the kinds.
TOP = 5
INTRO = (
    "Machines built within these tolerances (1 sigma, or the half-width for *uniform*) are "
    "driven with the nominal inverse kinematics over the task; the pose error they reach "
    "is first order (exact to the second order in the tolerances). With a tool set, the "
    "error is that of the tool centre point."
)


def kind_of(name: str) -> str:
    """The tolerance kind (a label of :data:`KINDS`) of a parameter name."""
    return next(label for key, label in KINDS if key in name or name.startswith(key))


def shares_by_kind(result: ToleranceResult) -> list[tuple[str, float, float]]:
    """(kind, position share, orientation share) of every kind with a share, in
    :data:`KINDS` order."""
    totals = {label: [0.0, 0.0] for _, label in KINDS}
    for s in result.sensitivities:
        total = totals[kind_of(s["name"])]
        total[0] += s["position_share"] if math.isfinite(s["position_share"]) else 0.0
        total[1] += s["orientation_share"] if math.isfinite(s["orientation_share"]) else 0.0
    return [(label, p, o) for label, (p, o) in totals.items() if p > 0 or o > 0]


def result_text(result: ToleranceResult, request: Study) -> str:
    """The study's figures and its sensitivity tables as markdown."""
    lines = [
        f"**{PERCENTILE:g}th percentile** of each machine's worst error over the task: "
        f"position {result.position_pct:.4g} mm, orientation "
        f"{math.degrees(result.orientation_pct):.4g}°",
        f"**Worst** sampled error: position {result.position_worst:.4g} mm, orientation "
        f"{math.degrees(result.orientation_worst):.4g}°",
        f"{request.samples:,} machines ({request.distribution}) over {len(request.poses):,} "
        f"task poses ({request.label})"
        + (", at the tool centre point" if request.tool is not None else ""),
    ]
    table = [
        "",
        "| Tolerance | share of position error² | share of orientation error² |",
        "|---|---:|---:|",
    ]
    table += [f"| {k} | {100 * p:.1f} % | {100 * o:.1f} % |" for k, p, o in shares_by_kind(result)]
    table += ["", "| Largest parameters | position | orientation |", "|---|---:|---:|"]
    table += [
        f"| {s['name']} | {100 * s['position_share']:.1f} % | "
        f"{100 * s['orientation_share']:.1f} % |"
        for s in result.sensitivities[:TOP]
    ]
    return "  \n".join(lines) + "\n" + "\n".join(table)


@dataclass
class Study:
    """One study's inputs, taken when *Run* is pressed."""

    label: str
    design: Design
    poses: np.ndarray
    tolerances: np.ndarray
    samples: int
    distribution: str
    seed: int
    axes: bool
    tool: ToolFrame | None
    notes: list = field(default_factory=list)


def run_study(study: Study, shared: SharedEngine, progress) -> ToleranceResult:
    """The tolerance study of ``study`` (``progress(poses done, poses in all)`` after each
    chunk, raising Cancelled to stop).  A study of at least :data:`LARGE_PAIRS` (pose,
    machine) pairs waits for the server's shared engine and runs its chunks there; a smaller
    one runs in this process (its threads use every core), without waiting."""

    def study_on(engine=None) -> ToleranceResult:
        return tolerance_study(
            study.design, study.poses, study.tolerances, study.samples,
            distribution=study.distribution, seed=study.seed, axes=study.axes,
            tool=study.tool, engine=engine, progress=progress,
        )  # fmt: skip

    if len(study.poses) * study.samples < LARGE_PAIRS:
        return study_on()
    # Waiting in line reports no progress; a cancelled job's progress raises and leaves it.
    with shared.turn(lambda: False, lambda ahead: progress(0, len(study.poses))) as engine:
        return study_on(engine)


def usable(design: Design, poses: np.ndarray) -> np.ndarray:
    """True (N,) for the task poses within the limits and away from singularities."""
    with np.errstate(invalid="ignore", divide="ignore"):
        inverse_condition = np.atleast_1d(conditioning(design, poses)[0])
    return reachability(design, poses).ok & (inverse_condition >= MIN_CONDITIONING)


def box_poses(pose: np.ndarray, size: float, points: int) -> np.ndarray:
    """A grid of ``points``³ positions on a cube of edge ``size`` about ``pose``'s position,
    at its orientation (one pose for one point)."""
    grid = box_grid(pose[:3], np.full(3, size), points)
    out = np.tile(pose, (len(grid), 1))
    out[:, :3] = grid
    return out


def thinned(poses: np.ndarray, most: int) -> np.ndarray:
    """At most ``most`` of ``poses``, evenly spread, first and last kept."""
    if len(poses) <= most:
        return poses
    return poses[np.linspace(0, len(poses) - 1, most).round().astype(int)]


class ToleranceView(RunView):
    """The tolerance boxes, ``Samples``, ``Distribution``, ``Seed``, the task, ``Run``,
    ``Cancel``, the progress and the results.

    Attributes
    ----------
    request : Study or None
        The inputs of the last run started.
    result : ToleranceResult or None
        The last result shown; ``shown`` is its study.  A change of the construction or the
        tool frame marks it out of date (it stays, with a note, until the next run).
    """

    title = "Tolerances"
    icon = viser.Icon.RULER_MEASURE
    what = "Tolerance study"

    def build(self) -> None:
        gui = self.gui
        self.result: ToleranceResult | None = None
        gui.add_markdown(INTRO)
        with gui.add_folder("Tolerances"):
            self.tolerances = {
                key: gui.add_number(label, value, min=0.0, step=0.001, hint=hint)
                for key, label, value, hint in TOLERANCES
            }
            self.samples = gui.add_number(
                "Samples",
                DEFAULT_SAMPLES,
                min=1,
                max=MAX_SAMPLES,
                step=1,
                hint=f"machines drawn (quasi-random), 1 to {MAX_SAMPLES:,}",
            )
            self.distribution = gui.add_dropdown(
                "Distribution", DISTRIBUTIONS, initial_value=DISTRIBUTIONS[0]
            )
            self.seed = gui.add_number("Seed", 0, min=0, step=1)
        with gui.add_folder("Task"):
            self.task = gui.add_dropdown("Task", TASKS, initial_value=TASKS[0])
            self.box = BoxInputs(
                gui, DEFAULT_BOX, DEFAULT_BOX_POINTS, MAX_BOX_POINTS,
                hint="grid points along each edge, about the current position",
            )  # fmt: skip
        self.add_run_controls(
            functools.partial(run_study, shared=self.ctx.shared.engine), "tolerance"
        )
        self.results = gui.add_markdown("")
        self.shown: Study | None = None
        self.on("design", lambda _: self._mark_stale())
        self.on("tool", lambda _: self._mark_stale())

    @property
    def stale(self) -> bool:
        """True when the result shown is of another construction or tool frame."""
        shown, state = self.shown, self.state
        return shown is not None and (shown.design != state.design or shown.tool != state.tool)

    def _mark_stale(self) -> None:
        if self.stale and not self.job.busy:
            self.status.content = STALE

    # ------------------------------------------------------------ inputs
    def task_poses(self) -> tuple[str, np.ndarray, list[str]]:
        """(label, task poses (P, 6), notes) of the task inputs; ValueError names a bad one."""
        state, notes = self.state, []
        if self.task.value == "Recording":
            recording = state.recording
            if len(recording) == 0:
                raise ValueError(
                    "Task: the recording holds no samples; record some with Sample data in the "
                    "Record tab, or choose Workspace box"
                )
            poses, label = recording.poses, f"the recording of {len(recording):,} samples"
            if len(poses) > MAX_POSES:
                notes.append(f"The recording was thinned evenly to {MAX_POSES:,} poses.")
                poses = thinned(poses, MAX_POSES)
        else:
            size, n = self.box.values()
            poses = box_poses(state.pose, size, n)
            label = f"a {size:g} mm box of {n}³ poses about the current pose"
        keep = usable(state.design, poses)
        if not keep.any():
            raise ValueError("Task: no task pose is within the limits and away from singularities")
        if not keep.all():
            notes.append(
                f"{int((~keep).sum()):,} of {len(poses):,} task poses outside the limits or "
                "near a singularity were left out."
            )
        return label, poses[keep], notes

    def make_request(self) -> Study:
        """The study the inputs describe; ValueError names the bad input."""
        values = {}
        for key, label, _, _ in TOLERANCES:
            value = float(self.tolerances[key].value)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{label} must be a finite number >= 0, got {value:g}")
            values[key] = value
        samples, seed = self.samples.value, self.seed.value
        if not (float(samples).is_integer() and 1 <= samples <= MAX_SAMPLES):
            raise ValueError(
                f"Samples must be a whole number in 1..{MAX_SAMPLES:,}, got {samples!r}"
            )
        if not (float(seed).is_integer() and seed >= 0):
            raise ValueError(f"Seed must be a whole number >= 0, got {seed!r}")
        design, axes = self.state.design, values["axis"] > 0
        params = GeometryParameters(design, axes)
        tolerances = tolerance_vector(
            params,
            base=values["base"],
            platform=values["platform"],
            motor_offset=math.radians(values["motor_offset"]),
            piston_offset=values["piston_offset"],
            axis=math.radians(values["axis"]),
        )
        if not tolerances.any():
            raise ValueError("Tolerances: give at least one that is above 0")
        label, poses, notes = self.task_poses()
        return Study(
            label, design, poses, tolerances, int(samples), self.distribution.value, int(seed),
            axes, self.state.tool, notes,
        )  # fmt: skip

    # ------------------------------------------------------------ running
    def running_text(self, study: Study) -> str:
        where = (
            " on the server's shared engine (after the run ahead, if any)"
            if len(study.poses) * study.samples >= LARGE_PAIRS
            else ""
        )
        return f"**Running**: {study.samples:,} machines over {len(study.poses):,} poses{where} ..."

    def _done(self, args, result: ToleranceResult) -> None:
        (study,) = args
        self._idle()
        self.result, self.shown = result, study
        self.status.content = "  \n".join(["**Done**.", *study.notes])
        self._mark_stale()
        self.results.content = result_text(result, study)
        top = shares_by_kind(result)
        largest = max(top, key=lambda t: t[1])[0] if top else "none"
        self.state.say(
            f"Tolerance study of {study.label}: {PERCENTILE:g}th percentile "
            f"{result.position_pct:.4g} mm, {math.degrees(result.orientation_pct):.4g} deg; "
            f"largest contribution: {largest}"
        )
