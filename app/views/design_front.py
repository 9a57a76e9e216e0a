"""What the Optimise tab shows of a run and its result, without handles: the record of a
run (:class:`Run`), its progress line, the front as chart data and a front design as text."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np

from hybridpm.model.units import pose_to_display
from hybridpm.optimize import OBJECTIVES, FrontDesign, OptimizationResult, SearchProgress, Task
from hybridpm.optimize.warmup import kernels_cached

from .design_task import VARIABLE_LABELS

FRONT_COLOR, PICKED_COLOR = "#2563eb", "#dc2626"
#: How a front design's construction is listed: Design attribute, label.
_DESIGN_ROWS = (
    ("inner_radius", VARIABLE_LABELS["inner_radius"]),
    ("outer_radius", VARIABLE_LABELS["outer_radius"]),
    ("stroke", VARIABLE_LABELS["stroke"]),
    ("platform_inner", VARIABLE_LABELS["platform_inner_radius"]),
    ("platform_outer", VARIABLE_LABELS["platform_outer_radius"]),
)


def axis_label(name: str) -> str:
    """An objective's label with its unit, for an axis."""
    o = OBJECTIVES[name]
    return f"{o.label} ({o.unit})" if o.unit else o.label


def value_text(name: str, value: float) -> str:
    """An objective's value with its unit."""
    unit = OBJECTIVES[name].unit
    return f"{value:.4g} {unit}" if unit else f"{value:.4g}"


def design_option(index: int, design: FrontDesign, objectives) -> str:
    """The dropdown entry of front design ``index`` (0-based): its objective values."""
    values = ", ".join(f"{n} {value_text(n, design.objectives[n])}" for n in objectives)
    return f"{index + 1}: {values}"


def front_chart(result: OptimizationResult, x: str, y: str, picked: int) -> tuple:
    """Chart data (x, the front's y, the picked design's y) sorted by x, as uPlot needs."""
    xs, ys = result.chart(x, y)
    order = np.argsort(xs, kind="stable")
    mark = np.where(order == picked, ys[order], np.nan)
    return xs[order], ys[order], mark


@dataclass
class Run:
    """One optimisation: its task and stop event, and what its background job has reported.

    ``phase`` is "queued" (``ahead`` runs before it), "starting" (the engine),
    "running" (``latest`` progress, ``history`` of (evaluations, best values));
    ``kernels_cached``: whether its first evaluation finds the compiled kernels in numba's
    cache (:func:`hybridpm.optimize.warmup.kernels_cached`) or compiles them.
    """

    task: Task
    kernels_cached: bool = field(default_factory=kernels_cached)
    stop: threading.Event = field(default_factory=threading.Event)
    phase: str = "queued"
    ahead: int = 0
    latest: SearchProgress | None = None
    history: list = field(default_factory=list)


def status_text(run: Run) -> str:
    """The progress line of a run: designs evaluated, best so far, time left."""
    if run.stop.is_set():
        return "Cancelling: the search stops after the designs being evaluated."
    if run.phase == "queued":
        if not run.ahead:
            return "Waiting for the engine."
        return (
            f"Waiting in line: {run.ahead} optimisation{'s' if run.ahead > 1 else ''} ahead "
            "(one runs at a time on this server)."
        )
    if run.phase == "starting":
        return "Starting the engine (dask workers; only the server's first run waits for this)."
    p = run.latest
    if p is None:
        if not run.kernels_cached:
            return (
                "Preparing the search: compiling the evaluation kernels first (once per "
                "machine, about a minute; `hybridpm compile-kernels` does it ahead)."
            )
        return "Preparing the search."
    best = (
        "; best so far: " + ", ".join(f"{n} {value_text(n, v)}" for n, v in p.best.items())
        if p.best
        else "; no design meets the task yet"
    )
    return (
        f"Generation {p.generation} of {run.task.generations}: {p.evaluations:,} of "
        f"{p.total:,} designs evaluated{best}; about {p.seconds_left:.0f} s left."
    )


def best_so_far(run: Run | None, result: OptimizationResult) -> tuple[np.ndarray, np.ndarray]:
    """Designs evaluated (M,) and the best value of the single objective then (M,), ending
    at the result's design.

    A report's best leaves out the generation being evaluated (the engine returns a
    generation's values at its end), so the last point is the result's own; reports of a
    cancelled generation, which the result does not count, are left out.
    """
    name = result.task.objectives[0]
    history = [
        (e, b.get(name, np.nan))
        for e, b in (run.history if run is not None else [])
        if e < result.evaluations
    ]
    history.append((result.evaluations, result.front[0].objectives[name]))
    evaluations, best = zip(*history, strict=True)
    return np.array(evaluations, dtype=float), np.array(best, dtype=float)


def points_series(label: str, color: str, size: float) -> dict:
    """A uPlot series drawn as points only (the line is transparent)."""
    return {
        "label": label,
        "stroke": "rgba(0, 0, 0, 0)",
        "points": {"show": True, "size": size, "space": 0, "fill": color, "stroke": color},
    }


def outcome_text(result: OptimizationResult) -> str:
    """What a finished (or cancelled) run found, in one line."""
    how = (
        f"{result.evaluations:,} designs evaluated in {result.seconds:.1f} s on "
        f"{result.workers} worker{'s' if result.workers > 1 else ''}, "
        f"{100 * result.feasible_fraction:.0f}% meet the task"
    )
    head = "**Cancelled**" if result.cancelled else "**Finished**"
    if result.front:
        kind = "front of the last finished generation" if result.cancelled else "front"
        return f"{head}: {how}; {kind}: {len(result.front)} design{'s' if len(result.front) > 1 else ''}."
    if result.cancelled and not result.evaluations:
        return f"{head} before a generation was finished: no front yet."
    name, share = result.most_failed()
    return (
        f"{head}: {how}; no design in the bounds meets the task: {name} fails for "
        f"{100 * share:.0f}% of the designs."
    )


def design_text(chosen: FrontDesign) -> str:
    """The construction of a front design in one line (mm); platform radii when they are
    not the base radii."""
    d = chosen.design
    rows = _DESIGN_ROWS if d.platform_inner_radius or d.platform_outer_radius else _DESIGN_ROWS[:3]
    return ", ".join(f"{label.lower()} {getattr(d, attr):.1f} mm" for attr, label in rows)


def worst_text(chosen: FrontDesign, task: Task) -> str:
    """Where a front design's worst pose is and what is worst there."""
    index = chosen.worst_pose
    part, k = task.pose_source(index)
    shown = pose_to_display(task.poses[index])
    which = next(
        (OBJECTIVES[n].label for n, w in chosen.worst_poses.items() if w == index),
        OBJECTIVES["conditioning"].label,
    )
    return (
        f"pose {index} ({part} {k}): x, y, z {', '.join(f'{v:.1f}' for v in shown[:3])} mm, "
        f"roll, pitch, yaw {', '.join(f'{v:.2f}' for v in shown[3:])} deg, the pose of its {which}"
    )


def picked_table(result: OptimizationResult, i: int) -> str:
    """Markdown of front design ``i``: its construction, objectives and worst pose."""
    chosen = result.front[i]
    rows = ["| | |", "|---|---:|"]
    rows += [f"| {label} | {getattr(chosen.design, a):.1f} mm |" for a, label in _DESIGN_ROWS]
    rows += [
        f"| {OBJECTIVES[n].label.capitalize()} | {value_text(n, v)} |"
        for n, v in chosen.objectives.items()
    ]
    head = f"**Design {i + 1} of {len(result.front)}**"
    return "\n".join([head, "", *rows, "", f"**Worst pose**: {worst_text(chosen, result.task)}"])
