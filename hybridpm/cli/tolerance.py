"""``hybridpm tolerance``: Monte Carlo tolerance study of a design over a task."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TextIO

from ..analysis.calibration import candidate_poses
from ..analysis.parameters import GeometryParameters
from ..analysis.tolerance import DISTRIBUTIONS, MAX_SAMPLES, tolerance_study, tolerance_vector
from ..model.toolframe import platform_from_commands
from .common import (
    UsageError,
    add_design_arguments,
    add_engine_arguments,
    add_tool_arguments,
    design_from,
    emit,
    tool_from,
)
from .dynamics import parse_trajectory

_EPILOG = f"""Tolerances are per coordinate: 1 sigma (normal) or the half-width (uniform).  The
task is the poses of --trajectory SPEC (the SPEC of hybridpm dynamics, e.g. csv:path.csv)
or --poses N random reachable poses.  Errors are those of the platform origin, or of the
tool centre point with --tool (the SPEC's poses are then tool commands).  At most
{MAX_SAMPLES:,} samples.  The task's poses go in chunks to this process (the default: its
threads use every core), to a local dask cluster of --workers N processes, or to an
existing cluster (--scheduler ADDRESS), as for hybridpm optimize; the result is the same
on each.

example:
  hybridpm tolerance --design machine.json --base 0.05 --platform 0.05 --motor-offset 0.01 \\
      --piston-offset 0.02 --poses 1000 --samples 100000 --json"""


def register(sub) -> None:
    """Add the ``tolerance`` sub-command."""
    p = sub.add_parser(
        "tolerance",
        help="pose error of machines built within tolerances (Monte Carlo)",
        description="Monte Carlo tolerance study (quasi-random samples, first-order errors "
        "validated against exact forward kinematics).",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_design_arguments(p)
    add_tool_arguments(p)
    for name, unit, what in _TOLERANCES:
        p.add_argument(f"--{name}", type=float, default=0.0, metavar=unit, help=what)
    p.add_argument("--distribution", choices=DISTRIBUTIONS, default="normal")
    p.add_argument("--samples", type=int, default=100_000, metavar="N")
    task = p.add_mutually_exclusive_group()
    task.add_argument("--trajectory", metavar="SPEC", help="task: the poses of a motion")
    task.add_argument(
        "--poses", type=int, default=1000, metavar="N", help="task: N random reachable poses"
    )
    p.add_argument(
        "--validate", type=int, default=20, metavar="K", help="machines checked by exact FK"
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--top", type=int, default=10, metavar="K", help="sensitivities listed")
    add_engine_arguments(p, workers=1)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_run)


#: Tolerance options: name, unit, help.
_TOLERANCES = (
    ("base", "MM", "base point coordinates"),
    ("platform", "MM", "platform point coordinates"),
    ("motor-offset", "DEG", "motor zero offsets"),
    ("piston-offset", "MM", "piston zero offsets"),
    ("axis", "DEG", "motor-axis tilts (adds the axis parameters)"),
)


class StudyBar:
    """A one-line progress bar of a study on ``stream`` (default: the current stderr)."""

    def __init__(self, stream: TextIO | None = None, width: int = 24):
        self.stream, self.width = stream, width

    def __call__(self, done: int, total: int) -> None:
        stream = sys.stderr if self.stream is None else self.stream
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        end = "\n" if done >= total else ""
        stream.write(f"\rtolerance [{bar}] {done}/{total} task poses  {end}")
        stream.flush()


def _run(args) -> int:
    design = design_from(args)
    tool = tool_from(args, design)
    axes = args.axis > 0
    params = GeometryParameters(design, axes)
    tol = tolerance_vector(
        params,
        base=args.base,
        platform=args.platform,
        motor_offset=math.radians(args.motor_offset),
        piston_offset=args.piston_offset,
        axis=math.radians(args.axis),
    )
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if not tol.any():
        raise UsageError("give at least one tolerance (--base, --platform, --motor-offset, ...)")
    if args.trajectory is not None:
        poses = parse_trajectory(args.trajectory, design)[0].poses
        if tool is not None:
            poses = platform_from_commands(tool, poses).reshape(-1, 6)
    else:
        poses = candidate_poses(design, args.poses, seed=args.seed)
    result = tolerance_study(
        design, poses, tol, args.samples, distribution=args.distribution, seed=args.seed,
        axes=axes, tool=tool, validate=max(0, args.validate),
        workers=None if args.scheduler else args.workers, scheduler=args.scheduler,
        progress=StudyBar() if sys.stderr.isatty() else None,
    )  # fmt: skip
    top = result.sensitivities[: max(0, args.top)]
    payload = {
        "samples": args.samples,
        "poses": len(poses),
        "distribution": args.distribution,
        "position_p95_mm": result.position_pct,
        "position_worst_mm": result.position_worst,
        "orientation_p95_deg": math.degrees(result.orientation_pct),
        "orientation_worst_deg": math.degrees(result.orientation_worst),
        "sensitivities": top,
        "validation": result.validation,
    }
    lines = [
        f"{args.samples:,} machines ({args.distribution}) over {len(poses):,} task poses",
        f"worst error over the task: 95th percentile {result.position_pct:.4g} mm, "
        f"{payload['orientation_p95_deg']:.4g} deg; worst {result.position_worst:.4g} mm, "
        f"{payload['orientation_worst_deg']:.4g} deg",
        "largest contributions (share of the squared position / orientation error):",
    ]
    lines += [
        f"  {s['name']:<20} {100 * s['position_share']:6.2f} % {100 * s['orientation_share']:6.2f} %"
        for s in top
    ]
    if result.validation:
        lines.append(
            f"first-order route against exact FK ({result.validation['samples']} machines): "
            f"{result.validation['max_difference']:.2g} relative"
        )
    emit(payload, args.json, "\n".join(lines))
    return 0
