"""Sub-commands ``hybridpm workspace`` and ``hybridpm design-study``, and their plots.

``workspace`` prints the volume of the constant-orientation workspace, its error estimate,
its bounds and the yaw range at the reset height; ``design-study`` writes a CSV of
:func:`hybridpm.analysis.study.design_study` (on the engine of :mod:`hybridpm.engine`) and PNG
plots of it (matplotlib, imported only here).
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path
from typing import TextIO

import numpy as np

from ..analysis.accuracy import DEFAULT_PISTON_SIGMA
from ..analysis.orientation import yaw_range
from ..analysis.study import MAX_STUDY_DESIGNS, STUDY_COLUMNS, design_study
from ..analysis.workspace import MAX_RESOLUTION, constant_orientation_workspace
from ..analysis.workspace_surface import workspace_surface
from ..io.meshfile import MESH_FORMATS, mesh_format, write_mesh
from .common import UsageError, add_design_arguments, add_engine_arguments, design_from, emit

_WORKSPACE_EPILOG = f"""\
The grid has RESOLUTION^3 nodes (4 to {MAX_RESOLUTION}; 256 takes about a minute); the volume
is in the design unit cubed, its error estimate on the safe side.

With --mesh the surface around the reachable grid nodes is written too, for CAD and mesh
tools; exit code 1 when nothing is reachable, so no surface is written.

examples:
  hybridpm workspace --inner-radius 1000 --outer-radius 1500 --stroke 2000
  hybridpm workspace --design machine.json --orientation 10 0 0 --resolution 96 --json
  hybridpm workspace --inner-radius 1000 --outer-radius 1500 --mesh workspace.stl"""

_STUDY_EPILOG = f"""\
Every pair of radii with outer > inner is one design (at most {MAX_STUDY_DESIGNS:,} pairs);
the study writes DIR/design_study.csv and the plots DIR/workspace.png, DIR/rotation.png
and DIR/accuracy.png, and says where.

example:
  hybridpm design-study --inner-radii 600 1000 1400 --outer-radii 1200 1600 2000 \\
      --resolution 16 --workers 2 --out study"""


def register(sub) -> None:
    """Add the ``workspace`` and ``design-study`` sub-commands."""
    raw = argparse.RawDescriptionHelpFormatter
    ws = sub.add_parser(
        "workspace",
        help="constant-orientation workspace and yaw range",
        description="Volume, error estimate and bounds of the constant-orientation workspace, "
        "and the yaw range at the reset height.",
        epilog=_WORKSPACE_EPILOG,
        formatter_class=raw,
    )
    add_design_arguments(ws)
    ws.add_argument(
        "--orientation",
        type=float,
        nargs=3,
        default=[0.0, 0.0, 0.0],
        metavar=("ROLL", "PITCH", "YAW"),
        help="platform orientation in degrees (default 0 0 0)",
    )
    ws.add_argument(
        "--resolution",
        type=int,
        default=64,
        metavar="N",
        help=f"grid nodes per axis, 4 to {MAX_RESOLUTION} (default 64)",
    )
    _add_limit_arguments(ws)
    ws.add_argument(
        "--mesh",
        metavar="FILE",
        help="also write the workspace's surface to FILE ("
        + ", ".join(f".{f}" for f in MESH_FORMATS)
        + "; in the design unit)",
    )
    ws.add_argument("--json", action="store_true", help="print JSON")
    ws.set_defaults(run=_run_workspace)

    st = sub.add_parser(
        "design-study",
        help="workspace and accuracy over a grid of radii",
        description="Workspace, rotation capability, accuracy and stiffness of every design "
        "over a grid of radii (on a local or external dask cluster), as CSV and plots.",
        epilog=_STUDY_EPILOG,
        formatter_class=raw,
    )
    st.add_argument("--inner-radii", type=float, nargs="+", required=True, metavar="RA")
    st.add_argument("--outer-radii", type=float, nargs="+", required=True, metavar="RB")
    st.add_argument("--stroke", type=float, default=2000.0, metavar="S")
    st.add_argument(
        "--resolution",
        type=int,
        default=24,
        metavar="N",
        help=f"grid nodes per axis, 4 to {MAX_RESOLUTION} (default 24)",
    )
    st.add_argument(
        "--motor-sigma", type=float, default=0.01, metavar="DEG", help="motor error, degrees"
    )
    st.add_argument(
        "--piston-sigma", type=float, default=DEFAULT_PISTON_SIGMA, metavar="L", help="piston error"
    )
    _add_limit_arguments(st)
    add_engine_arguments(st)
    st.add_argument(
        "--out",
        default="design-study",
        metavar="DIR",
        help="output directory (default design-study)",
    )
    st.set_defaults(run=_run_design_study)


def _add_limit_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--leg-radius",
        type=float,
        default=None,
        metavar="R",
        help="leg cylinder radius for interference (default stroke / 40; 0 turns it off)",
    )
    parser.add_argument(
        "--stewart", action="store_true", help="the 6-UPS Stewart platform on the same anchors"
    )


def _run_workspace(args) -> int:
    design = design_from(args)
    if args.mesh is not None:  # a bad name or folder fails before the work, not after it
        mesh_format(args.mesh)
        if not Path(args.mesh).parent.is_dir():
            raise UsageError(f"cannot write to {args.mesh}: no folder {Path(args.mesh).parent}")
    rpy = np.radians(args.orientation)
    ws = constant_orientation_workspace(
        design, rpy, args.resolution, leg_radius=args.leg_radius, stewart=args.stewart
    )
    yr = yaw_range(design, leg_radius=args.leg_radius, stewart=args.stewart)
    yaw = [math.degrees(yr.low), math.degrees(yr.high)]
    bounds = [[float(v) for v in row] for row in ws.bounds]
    payload = {
        "volume": ws.volume,
        "volume_error": ws.volume_error,
        "bounds": bounds,
        "yaw_range_deg": yaw,
        "yaw_full_turn": yr.full,
        "orientation_deg": [float(v) for v in args.orientation],
        "resolution": args.resolution,
        "stewart": args.stewart,
    }
    roll, pitch, yaw_deg = args.orientation
    lines = [
        f"{'Stewart counterpart' if args.stewart else 'hybrid'} workspace at roll {roll:g}, "
        f"pitch {pitch:g}, yaw {yaw_deg:g} deg ({args.resolution}^3 grid)",
        f"volume: {ws.volume:.6g} +- {ws.volume_error:.2g}",
        "bounds: "
        + ", ".join(f"{a} {lo:.2f} .. {hi:.2f}" for a, (lo, hi) in zip("xyz", bounds, strict=True)),
        f"yaw range at (0, 0, {design.stroke:g}): {yaw[0]:.2f} .. {yaw[1]:.2f} deg"
        + (" (full turn)" if yr.full else ""),
    ]
    code = 0
    if args.mesh is not None:
        vertices, faces = workspace_surface(ws)
        if len(faces):
            path = Path(args.mesh)
            _written_to(path, lambda: write_mesh(path, vertices, faces))
            payload["mesh"] = str(path)
            lines.append(f"surface: {len(faces):,} triangles written to {path}")
        else:
            payload["mesh"] = None
            lines.append("surface: none written, nothing is reachable")
            code = 1
    emit(payload, args.json, "\n".join(lines))
    return code


class TextProgress:
    """A one-line text progress bar ``label [#####.....] done/total`` on ``stream``
    (default: the current stderr)."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30):
        self.label, self.stream, self.width = label, stream, width

    def __call__(self, done: int, total: int) -> None:
        stream = sys.stderr if self.stream is None else self.stream  # stderr as of now
        filled = self.width * done // max(total, 1)
        bar = "#" * filled + "." * (self.width - filled)
        end = "\n" if done >= total else ""
        stream.write(f"\r{self.label} [{bar}] {done}/{total}{end}")
        stream.flush()


def _run_design_study(args) -> int:
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out} is a file, not a directory")
    # Made before the study runs, so a bad --out fails at once, not after the work.
    _written_to(out, lambda: out.mkdir(parents=True, exist_ok=True))
    rows = design_study(
        args.inner_radii,
        args.outer_radii,
        args.stroke,
        resolution=args.resolution,
        motor_sigma=math.radians(args.motor_sigma),
        piston_sigma=args.piston_sigma,
        leg_radius=args.leg_radius,
        stewart=args.stewart,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=TextProgress("design study"),
    )
    csv_path = out / "design_study.csv"
    _written_to(out, lambda: write_study_csv(rows, csv_path))
    pngs = _written_to(out, lambda: plot_design_study(rows, out))
    print(f"wrote {csv_path} ({len(rows)} designs) and " + ", ".join(str(p) for p in pngs))
    return 0


def _written_to(out: Path, write):
    """``write()``, with a failure to write in ``out`` as one usage-error line."""
    try:
        return write()
    except OSError as exc:
        raise UsageError(f"cannot write to {out}: {exc.strerror or exc}") from None


def write_study_csv(rows: list[dict], path: Path) -> None:
    """Write design-study rows with the header ``STUDY_COLUMNS``."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=STUDY_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


#: Plot files of a design study: file name -> [(column, title), ...].
STUDY_PLOTS = {
    "workspace.png": [
        ("volume", "volume at orientation 0"),
        ("volume_roll15", "volume at roll 15 deg"),
        ("orientation_fraction", "share of orientations at reset"),
        ("dexterity_mean", "mean dexterity at orientation 0"),
    ],
    "rotation.png": [
        ("yaw_span_deg", "yaw range at reset (deg)"),
        ("min_tilt_deg", "smallest largest tilt at reset (deg)"),
    ],
    "accuracy.png": [
        ("piston_position_error", "position error from pistons"),
        ("piston_orientation_error_deg", "orientation error from pistons (deg)"),
        ("motor_position_error", "position error from motors"),
        ("motor_orientation_error_deg", "orientation error from motors (deg)"),
    ],
}


def plot_design_study(rows: list[dict], out_dir: Path) -> list[Path]:
    """Heat maps over (inner radius, outer radius) of the study columns; the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    inner = sorted({r["inner_radius"] for r in rows})
    outer = sorted({r["outer_radius"] for r in rows})
    paths = []
    for name, panels in STUDY_PLOTS.items():
        cols = 2
        nrows = math.ceil(len(panels) / cols)
        fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.2 * nrows), squeeze=False)
        for ax, (column, title) in zip(axes.flat, panels, strict=False):
            grid = np.full((len(outer), len(inner)), np.nan)
            for r in rows:
                grid[outer.index(r["outer_radius"]), inner.index(r["inner_radius"])] = r[column]
            image = ax.imshow(
                np.where(np.isfinite(grid), grid, np.nan), origin="lower", aspect="auto"
            )
            ax.set_xticks(range(len(inner)), [f"{v:g}" for v in inner])
            ax.set_yticks(range(len(outer)), [f"{v:g}" for v in outer])
            ax.set_xlabel("inner radius")
            ax.set_ylabel("outer radius")
            ax.set_title(title, fontsize=9)
            fig.colorbar(image, ax=ax)
        for ax in axes.flat[len(panels) :]:
            ax.set_visible(False)
        fig.tight_layout()
        path = out_dir / name
        fig.savefig(path, dpi=80)
        plt.close(fig)
        paths.append(path)
    return paths
