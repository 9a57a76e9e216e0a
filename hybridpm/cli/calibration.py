"""``hybridpm calibrate``: identify a built machine's geometry from measurements."""

from __future__ import annotations

import argparse
import math

from ..analysis.calibration import LOSSES, NoiseModel, calibrate
from ..io.designfile import write_design
from ..io.measurements import HEADER, read_measurements
from ..model.units import flagged_to_display
from .common import UsageError, add_design_arguments, design_from, emit

_EPILOG = f"""The measurement file is CSV with the header line
  {HEADER}
and one measurement per row: the measured platform pose (mm, degrees) and the six actuator
readings at it (motors in degrees, pistons in mm).

Parameters (42, or 48 with --axes): per leg the base point (on a motor leg along its axis,
e1, e2; on a piston leg x, y, z), the platform point (x, y, z), each actuator's offset
(reading = geometric value + offset) and with --axes the motor-axis tilts.  The base point
of a motor leg along its own axis cannot be identified: it is fixed and named.

example:
  hybridpm calibrate measured.csv --design nominal.json --out calibrated.json --json"""


#: The noise options: NoiseModel field, unit on the command line, what it is.
_SIGMAS = (
    ("position", "MM", "pose position (per coordinate)"),
    ("orientation", "DEG", "pose orientation (per rotation component)"),
    ("motor", "DEG", "motor reading"),
    ("piston", "MM", "piston reading"),
)


def register(sub) -> None:
    """Add the ``calibrate`` sub-command."""
    p = sub.add_parser(
        "calibrate",
        help="identify the built geometry from measured poses and readings",
        description="Kinematic calibration by weighted least squares on the actuator residuals.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("measurements", metavar="MEASUREMENTS.csv")
    add_design_arguments(p)
    p.add_argument("--out", metavar="CALIBRATED.json", help="write the calibrated design file")
    p.add_argument("--axes", action="store_true", help="identify the motor-axis directions too")
    p.add_argument("--loss", choices=LOSSES, default="linear", help="robust loss (default linear)")
    default = NoiseModel()
    for field, unit, what in _SIGMAS:
        value = getattr(default, field)
        shown = math.degrees(value) if unit == "DEG" else value
        p.add_argument(
            f"--sigma-{field}",
            type=float,
            default=shown,
            metavar=unit,
            help=f"{what} noise, 1 sigma (default {shown:g})",
        )
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_run)


def _run(args) -> int:
    design = design_from(args)
    noise = NoiseModel(
        **{
            f: math.radians(getattr(args, f"sigma_{f}"))
            if unit == "DEG"
            else getattr(args, f"sigma_{f}")
            for f, unit, _ in _SIGMAS
        }
    )
    poses, readings = read_measurements(args.measurements)
    try:
        result = calibrate(design, poses, readings, axes=args.axes, noise=noise, loss=args.loss)
    except ValueError as exc:
        raise UsageError(f"{args.measurements}: {exc}") from None
    angles = result.parameters.is_angle
    nominal, estimate = (flagged_to_display(v, angles) for v in (result.nominal, result.estimate))
    std = flagged_to_display(result.std_error, angles)
    ident = result.identifiability
    rows = [
        {
            "name": name,
            "unit": "deg" if angles[j] else "mm",
            "nominal": nominal[j],
            "estimate": estimate[j],
            "std_error": std[j],
            "identifiable": bool(ident.identifiable[j]),
        }
        for j, name in enumerate(result.parameters.names)
    ]
    payload = {
        "parameters": rows,
        "rms_before": _rms(result.rms_before),
        "rms_after": _rms(result.rms_after),
        "identifiable": [r["name"] for r in rows if r["identifiable"]],
        "redundant": list(ident.redundant),
        "condition_number": ident.condition_number,
        "rank": ident.rank,
        "observability": ident.observability,
        "variance_factor": result.variance_factor,
        "measurements": len(poses),
        "out": args.out,
        "written": [args.out] if args.out else [],
    }
    lines = [
        f"{len(poses)} measurements, {ident.rank} of {len(rows)} parameters identifiable "
        f"(condition number {ident.condition_number:.4g})",
        f"{'parameter':<22}{'nominal':>14}{'estimate':>14}{'change':>12}{'std error':>12}",
    ]
    for r in rows:
        change = r["estimate"] - r["nominal"]
        err = f"{r['std_error']:>12.3g}" if r["identifiable"] else f"{'fixed':>12}"
        lines.append(
            f"{r['name']:<22}{r['nominal']:>14.6f}{r['estimate']:>14.6f}{change:>12.4g}{err} {r['unit']}"
        )
    for label, rms in (("before", payload["rms_before"]), ("after", payload["rms_after"])):
        lines.append(
            f"rms {label}: position {rms['position_mm']:.4g} mm, orientation "
            f"{rms['orientation_deg']:.4g} deg (motors {rms['motor_deg']:.3g} deg, pistons "
            f"{rms['piston_mm']:.3g} mm)"
        )
    if ident.redundant:
        lines.append("redundant (fixed): " + ", ".join(ident.redundant))
    if args.out:
        try:
            write_design(args.out, result.design)
        except OSError as exc:
            raise UsageError(f"cannot write {args.out}: {exc.strerror or exc}") from None
        lines.append(f"wrote {args.out}")
    emit(payload, args.json, "\n".join(lines))
    return 0


def _rms(summary: dict) -> dict:
    return {
        "position_mm": summary["position"],
        "orientation_deg": math.degrees(summary["orientation"]),
        "motor_deg": math.degrees(summary["motor"]),
        "piston_mm": summary["piston"],
        "fk_failures": summary["fk_failures"],
    }
