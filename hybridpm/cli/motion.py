"""``hybridpm check-trajectory`` and ``hybridpm setpoints``: a motion before it runs, and
the actuator setpoints a drive controller plays."""

from __future__ import annotations

import argparse
import math

from ..analysis.trajectory_check import MIN_CONDITIONING, check_trajectory
from ..io.textfile import write_text
from ..io.trajectorycsv import format_setpoints
from ..kinematics.setpoints import platform_motion, setpoints
from .common import (
    UsageError,
    add_design_arguments,
    add_tool_arguments,
    design_from,
    emit,
    tool_from,
)
from .dynamics import SPEC_HELP, parse_trajectory

_TOOL_NOTE = """
With --tool / --pivot every pose of the SPEC, the reset pose (0, 0, stroke, 0, 0, 0) that
generated motions start from included, is a command in that tool frame; an .ikd recording
(file:) carries its own frame and cannot take --tool.

examples:
  hybridpm check-trajectory --design machine.json --trajectory csv:path.csv --rate 500
  hybridpm setpoints --design machine.json --trajectory circle:200:4 --rate 1000 \\
      --out setpoints.csv --velocities"""


def _common(p: argparse.ArgumentParser) -> None:
    add_design_arguments(p)
    add_tool_arguments(p)
    p.add_argument("--trajectory", required=True, metavar="SPEC", help="see below")
    p.add_argument(
        "--leg-radius",
        type=float,
        default=None,
        metavar="R",
        help="leg cylinder radius for interference (default stroke / 40; 0 off)",
    )
    p.add_argument(
        "--min-conditioning",
        type=float,
        default=MIN_CONDITIONING,
        metavar="C",
        help=f"smallest inverse condition number allowed (default {MIN_CONDITIONING:g})",
    )
    p.add_argument("--max-motor-speed", type=float, default=math.inf, metavar="DEG_S")
    p.add_argument(
        "--max-piston-speed",
        type=float,
        default=math.inf,
        metavar="MM_S",
        help="piston speed limit in the design unit per second",
    )
    p.add_argument("--json", action="store_true")


def register(sub) -> None:
    """Add the ``check-trajectory`` and ``setpoints`` sub-commands."""
    epilog = SPEC_HELP.split("\n\nEfforts")[0] + "\n" + _TOOL_NOTE
    raw = argparse.RawDescriptionHelpFormatter
    check = sub.add_parser(
        "check-trajectory",
        help="check a motion against the limits and singularities before it runs",
        description="Check every sample (and every step between samples) of a motion; exit "
        "code 1 and the first bad sample with its reasons when it fails.",
        epilog=epilog,
        formatter_class=raw,
    )
    _common(check)
    check.add_argument(
        "--rate",
        type=float,
        default=None,
        metavar="HZ",
        help="check at this rate (default: the motion's own samples)",
    )
    check.set_defaults(run=_run_check)

    sp = sub.add_parser(
        "setpoints",
        help="actuator setpoints of a motion as CSV at a fixed rate",
        description="Write the actuator readings (motors in degrees, pistons in mm, offsets "
        "included) of a motion at a fixed rate, after checking it (exit code 1 and nothing "
        "written when the check fails).",
        epilog=epilog,
        formatter_class=raw,
    )
    _common(sp)
    sp.add_argument("--rate", type=float, required=True, metavar="HZ")
    sp.add_argument("--out", required=True, metavar="FILE.csv")
    sp.add_argument("--velocities", action="store_true", help="add the actuator rates")
    sp.add_argument("--no-check", action="store_true", help="write even if the check fails")
    sp.set_defaults(run=_run_setpoints)


def _motion(args):
    """Design, trajectory, the tool, and the checked motion (times, poses, twists, setpoints)."""
    design = design_from(args)
    tool = tool_from(args, design)
    if tool is not None and args.trajectory.startswith("file:"):
        raise UsageError(
            "an .ikd recording carries its own tool frame: --tool does not apply to file:"
        )
    traj, notes = parse_trajectory(args.trajectory, design)
    if args.rate is not None:
        try:
            sp = setpoints(design, traj, args.rate, tool)
        except ValueError as exc:
            raise UsageError(f"--rate: {exc}") from None
        times, poses, twists = sp.times, sp.poses, sp.twists
    else:
        sp = None
        times = traj.times
        poses, twists = platform_motion(traj.poses, traj.pose_rates, tool)
    check = check_trajectory(
        design, times, poses, twists=twists, leg_radius=args.leg_radius,
        min_conditioning=args.min_conditioning,
        max_motor_speed=math.radians(args.max_motor_speed),
        max_piston_speed=args.max_piston_speed,
    )  # fmt: skip
    return check, times, notes, sp


def _report(check, times, notes) -> tuple[dict, list[str]]:
    payload = {
        "ok": check.ok,
        "samples": int(times.size),
        "duration_s": float(times[-1] - times[0]),
        "first_bad": check.first_bad,
        "time_s": check.time,
        "reasons": check.reasons,
        "bad_samples": check.bad_samples,
        "min_inverse_condition": check.min_conditioning,
        "min_inverse_condition_time_s": check.min_conditioning_time,
        "warnings": notes,
    }
    lines = [f"{times.size} samples over {payload['duration_s']:.6g} s"]
    if check.ok:
        lines.append("ok: every sample within the limits and away from singularities")
    else:
        lines.append(
            f"first bad sample {check.first_bad} at t = {check.time:.6g} s ({check.bad_samples} "
            "bad): " + "; ".join(check.reasons)
        )
    lines.append(
        f"smallest inverse condition number {check.min_conditioning:.3g} at "
        f"t = {check.min_conditioning_time:.6g} s"
    )
    return payload, lines + notes


def _run_check(args) -> int:
    check, times, notes, _ = _motion(args)
    payload, lines = _report(check, times, notes)
    emit(payload, args.json, "\n".join(lines))
    return 0 if check.ok else 1


def _run_setpoints(args) -> int:
    check, times, notes, sp = _motion(args)
    payload, lines = _report(check, times, notes)
    payload.update(rate_hz=args.rate, out=None, written=[])
    if check.ok or args.no_check:
        write_text(
            args.out,
            format_setpoints(sp.times, sp.positions, sp.velocities if args.velocities else None),
        )
        payload["out"] = args.out
        payload["written"].append(args.out)
        lines.append(f"wrote {args.out} ({sp.times.size} setpoints at {args.rate:g} Hz)")
    else:
        lines.append(f"nothing written to {args.out} (use --no-check to write anyway)")
    emit(payload, args.json, "\n".join(lines))
    return 0 if check.ok else 1
