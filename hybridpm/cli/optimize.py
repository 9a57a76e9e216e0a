"""``hybridpm optimize``: construction parameters optimised for a task file.

Prints the front (or the best design), with a progress bar on stderr; ``--out`` writes the
front as CSV, a Pareto plot (PNG, matplotlib, imported only here) and every front design as
an ``.ikd`` file holding its construction and its worst task pose, ready to open in the app.
Exit code 1 when no design in the bounds satisfies the task, 2 for a malformed task.
``hybridpm compile-kernels`` compiles the evaluation's kernels ahead (once per machine).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import sys
import time
from pathlib import Path
from typing import TextIO

from ..io.ikd import format_ikd, sample_rows
from ..kinematics.inverse import inverse_kinematics
from ..optimize import OBJECTIVES, load_task, optimize
from ..optimize.check import DesignCheck
from ..optimize.search import FrontDesign, OptimizationResult, SearchProgress
from ..optimize.task import DESIGN_VARIABLES
from ..optimize.warmup import compile_kernels, kernels_cached
from .common import UsageError, add_engine_arguments, emit

EPILOG = (
    """\
The task file (JSON, mm and degrees; schema and defaults in docs/optimize.md), at its
smallest:
  {"poses": [[0, 0, 2000, 0, 0, 0], [300, -200, 1800, 10, -5, 20]],
   "requirements": {"min_conditioning": 0.05},
   "variables": {"inner_radius": [500, 1500], "outer_radius": [800, 2500]},
   "fixed": {"stroke": 2000},
   "objectives": ["footprint", "conditioning"]}

objectives: """
    + ", ".join(OBJECTIVES)
    + """

example:
  hybridpm optimize assets/tasks/circle_tilt.json --population 40 --generations 30 --out front

Exit code 1 when no design in the bounds satisfies the task (the message names the
requirement that fails most often), 2 for a malformed task file or bad options."""
)


def register(sub) -> None:
    """Add the ``optimize`` sub-command to the ``hybridpm`` parser."""
    p = sub.add_parser(
        "optimize",
        help="construction parameters optimised for a task (NSGA-II on a dask cluster)",
        description="Find the construction parameters that best do a task: the Pareto "
        "front of its objectives under its requirements (pymoo NSGA-II, evaluated on a "
        "local or external dask cluster).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("task", metavar="TASK.json", help="the task file")
    p.add_argument(
        "--population",
        type=int,
        default=None,
        metavar="N",
        help="designs per generation (task default 40)",
    )
    p.add_argument(
        "--generations", type=int, default=None, metavar="G", help="generations (task default 30)"
    )
    p.add_argument(
        "--seed", type=int, default=None, metavar="S", help="random seed (task default 1)"
    )
    add_engine_arguments(p)
    p.add_argument(
        "--out",
        default=None,
        metavar="DIR",
        help="write front.csv, pareto.png and the designs here",
    )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_run_optimize)
    k = sub.add_parser(
        "compile-kernels",
        help="compile the optimiser's kernels once per machine (about a minute)",
        description="Compile the compiled kernels of the design evaluation into numba's "
        "cache beside the package, so that the first optimisation on this machine does not "
        "wait for them (later runs load them in under a second).",
        epilog="example:\n  hybridpm compile-kernels    # once, after installing",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    k.set_defaults(run=_run_compile)


class SearchBar:
    """A one-line progress bar of a search on ``stream`` (default: the current stderr):
    designs evaluated, the best values so far and the time left."""

    def __init__(self, stream: TextIO | None = None, width: int = 24):
        self.stream, self.width = stream, width

    def __call__(self, p: SearchProgress) -> None:
        stream = sys.stderr if self.stream is None else self.stream
        filled = self.width * p.evaluations // max(p.total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        best = ", ".join(f"{k} {v:.4g}" for k, v in p.best.items()) or "none feasible yet"
        end = "\n" if p.evaluations >= p.total else ""
        stream.write(
            f"\roptimize [{bar}] {p.evaluations}/{p.total} designs, best: {best}, "
            f"{p.seconds_left:.0f} s left  {end}"
        )
        stream.flush()


def _run_compile(args) -> int:
    start = time.perf_counter()
    compile_kernels()
    print(f"the design evaluation's kernels are ready ({time.perf_counter() - start:.1f} s)")
    return 0


def _run_optimize(args) -> int:
    task = load_task(args.task).with_search(args.population, args.generations, args.seed)
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.out and Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out} is a file, not a directory")
    if not kernels_cached():
        print(
            "optimize: compiling the evaluation kernels first (once per machine, about a "
            "minute; hybridpm compile-kernels does it ahead)",
            file=sys.stderr,
        )
    result = optimize(task, workers=args.workers, scheduler=args.scheduler, progress=SearchBar())
    lines = _report(result)
    payload = {**result.as_dict(), "written": []}
    if args.out:
        written = write_outputs(result, Path(args.out))
        designs = len(written) - 2
        lines.append(
            f"wrote {written[0]}, {written[1]} and {designs} design file"
            f"{'s' if designs != 1 else ''} in {Path(args.out) / 'designs'}"
        )
        payload["written"] = [str(p) for p in written]
    if not result.front:
        message = _unsatisfiable(result)
        payload["error"] = message
        emit(payload, args.json, "\n".join(lines))
        print(f"hybridpm: {message}", file=sys.stderr)
        return 1
    emit(payload, args.json, "\n".join(lines))
    return 0


def _unsatisfiable(result: OptimizationResult) -> str:
    if result.cancelled:
        return "cancelled before a feasible design was found"
    name, share = result.most_failed()
    text = (
        f"no design in the bounds satisfies the task: {name} fails most often "
        f"({100 * share:.0f}% of the {result.evaluations} designs evaluated)"
    )
    d = result.least_violating
    if d is not None and name == "reachability":
        check = DesignCheck(d, result.task)
        bad = int((~check.reachable).argmax())
        source, index = result.task.pose_source(bad)
        reasons = check.limits().reasons(bad)
        text += (
            f"; e.g. the least violating design {d.inner_radius:.0f}/{d.outer_radius:.0f} mm "
            f"misses {source}[{index}]: " + "; ".join(reasons[:2])
        )
    return text


def _columns(result: OptimizationResult) -> list[str]:
    return list(DESIGN_VARIABLES) + list(result.task.objectives) + ["worst_pose"]


def _row(f: FrontDesign) -> dict:
    data = f.as_dict()
    return {**data["design"], **data["objectives"], "worst_pose": f.worst_pose}


def _report(result: OptimizationResult) -> list[str]:
    task = result.task
    head = (
        f"{task.name}: {result.evaluations} designs evaluated in {result.seconds:.1f} s on "
        f"{result.workers} worker{'s' if result.workers != 1 else ''}, "
        f"{100 * result.feasible_fraction:.0f}% feasible"
        + (" (cancelled)" if result.cancelled else "")
    )
    lines = [head]
    if not result.front:
        return lines
    names = [n for n in DESIGN_VARIABLES if n in task.variables]
    label = (
        "best design" if len(task.objectives) == 1 else f"Pareto front, {len(result.front)} designs"
    )
    lines.append(
        label
        + " (mm; "
        + ", ".join(f"{n} {OBJECTIVES[n].unit or '-'}" for n in task.objectives)
        + ")"
    )
    header = names + list(task.objectives) + ["worst pose"]
    lines.append("  ".join(f"{h:>14}" for h in header))
    for f in result.front:
        d = f.as_dict()["design"]
        cells = [f"{d[n]:>14.1f}" for n in names] + [
            f"{f.objectives[n]:>14.6g}" for n in task.objectives
        ]
        cells.append(f"{f.worst_pose:>14d}")
        lines.append("  ".join(cells))
    if result.rejected:
        lines.append(f"note: {result.rejected} designs failed the re-check and were left out")
    return lines


def write_outputs(result: OptimizationResult, out: Path) -> list[Path]:
    """front.csv, pareto.png and designs/design_NN.ikd in ``out``; the paths written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        designs = out / "designs"
        designs.mkdir(exist_ok=True)
        csv_path = out / "front.csv"
        with open(csv_path, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=_columns(result))
            writer.writeheader()
            writer.writerows(_row(f) for f in result.front)
        written = [csv_path, plot_front(result, out / "pareto.png")]
        for i, f in enumerate(result.front, start=1):
            path = designs / f"design_{i:02d}.ikd"
            path.write_text(design_block(f, result.task))
            written.append(path)
    except OSError as exc:
        raise UsageError(f"cannot write to {out}: {exc.strerror or exc}") from None
    return written


def design_block(front_design: FrontDesign, task) -> str:
    """An ``.ikd`` file of the design: its construction and one sample at its worst pose."""
    d = front_design.design
    pose = task.poses[front_design.worst_pose]
    text = format_ikd(d, sample_rows([0.0], [pose], [inverse_kinematics(d, pose)]))
    header, _, rest = text.partition("\n")
    extra = [
        f"# platform_inner_radius: {d.platform_inner!r} mm",
        f"# platform_outer_radius: {d.platform_outer!r} mm",
        "# objectives: " + ", ".join(f"{k} {v:.6g}" for k, v in front_design.objectives.items()),
        f"# sample: worst task pose {front_design.worst_pose}",
    ]
    return "\n".join([header, *extra, rest])


def plot_front(result: OptimizationResult, path: Path) -> Path:
    """The front in every pair of objectives (one panel per pair) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(result.task.objectives)
    pairs = list(itertools.combinations(names, 2)) or [(names[0], names[0])]
    cols = min(3, len(pairs))
    rows = math.ceil(len(pairs) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.6 * rows), squeeze=False)
    for ax, (x, y) in zip(axes.flat, pairs, strict=False):
        if result.front:
            xs, ys = result.chart(x, y)
            ax.plot(xs, ys, "o", color="tab:blue")
        for name, setter in ((x, ax.set_xlabel), (y, ax.set_ylabel)):
            o = OBJECTIVES[name]
            setter(f"{o.label} ({o.unit})" if o.unit else o.label, fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(pairs) :]:
        ax.set_visible(False)
    fig.suptitle(f"{result.task.name}: {len(result.front)} designs", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
