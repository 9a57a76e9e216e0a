"""``hybridpm dynamics``: actuator efforts and speeds for a platform trajectory."""

from __future__ import annotations

import argparse
import csv
import math

import numpy as np

from ..dynamics.actuator_limits import ActuatorLimits, check_actuators
from ..dynamics.inverse import inverse_dynamics
from ..kinematics.inverse import reachability
from ..kinematics.jacobian import conditioning
from ..kinematics.trajectory_spec import DEFAULT_SAMPLES, parse_spec
from ..model.legs import ACTUATOR_NAMES
from ..model.units import length_scale
from .common import (
    UsageError,
    add_design_arguments,
    add_mass_arguments,
    design_from,
    emit,
    massprops_from,
)

SPEC_HELP = """\
trajectory SPEC (lengths in the design unit, angles in degrees, times in s; every motion
but quintic, file and csv is about the reset pose (0, 0, stroke, 0, 0, 0)):
  rest:T                         at rest for T s
  quintic:X,Y,Z,R,P,W:T          rest to rest from the reset pose to pose X..W in T s
  quintic:X,Y,Z,R,P,W:X,Y,Z,R,P,W:T
                                 rest to rest between two poses
  circle:RADIUS:PERIOD[:TURNS]   horizontal circle of the platform origin, TURNS (default 1)
  sine:COORD:AMPL:FREQ:T         COORD (x y z roll pitch yaw) + AMPL sin(2 pi FREQ t), T s
  file:PATH                      a recorded .ikd file (time and pose columns; a recording
                                 in a tool frame is converted to platform poses)
  csv:PATH                       a trajectory CSV: header time_s,x_mm,y_mm,z_mm,roll_deg,
                                 pitch_deg,yaw_deg (any order; units s|ms, mm|cm|m, deg|rad)"""

DYNAMICS_HELP = (
    SPEC_HELP
    + """

Efforts are motor torques (N m) and piston forces (N), positive towards increasing motor
angle and piston length; speeds are rad/s and m/s.  Exit code 1 when a --max-* limit is
exceeded, 2 on bad input."""
)

#: Inverse condition number of the homogeneous Jacobian below which the output warns.
_NEAR_SINGULAR = 1e-3


def register(sub) -> None:
    """Add the ``dynamics`` sub-command to the ``hybridpm`` parser."""

    p = sub.add_parser(
        "dynamics",
        help="actuator torques, forces and speeds along a trajectory",
        description="Inverse dynamics along a platform trajectory (SI results).",
        epilog=DYNAMICS_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_design_arguments(p, stroke_required=True)
    add_mass_arguments(p)
    p.add_argument(
        "--rod-mass",
        type=float,
        default=0.0,
        metavar="KG",
        help="mass of each translating input link (piston rod)",
    )
    p.add_argument(
        "--gravity",
        type=float,
        nargs=3,
        default=(0.0, 0.0, -9.81),
        metavar=("GX", "GY", "GZ"),
        help="m/s^2 in the base frame",
    )
    add_trajectory_arguments(p)
    p.add_argument("--method", choices=("newton-euler", "lagrange"), default="newton-euler")
    p.add_argument("--max-torque", type=float, default=math.inf, metavar="NM")
    p.add_argument("--max-force", type=float, default=math.inf, metavar="N")
    p.add_argument("--max-motor-speed", type=float, default=math.inf, metavar="RAD_S")
    p.add_argument("--max-piston-speed", type=float, default=math.inf, metavar="M_S")
    p.add_argument("--json", action="store_true")
    p.add_argument("--csv", metavar="FILE", help="write the time series to FILE")
    p.set_defaults(run=_run_dynamics)


def add_trajectory_arguments(parser: argparse.ArgumentParser) -> None:
    """``--trajectory SPEC`` and ``--samples N`` (see :func:`trajectory_from`)."""
    parser.add_argument("--trajectory", required=True, metavar="SPEC", help="see below")
    parser.add_argument(
        "--samples",
        type=int,
        default=None,
        metavar="N",
        help=f"samples of the motion (default {DEFAULT_SAMPLES}; for file: the recorded ones)",
    )


def trajectory_from(args: argparse.Namespace, design):
    """The trajectory of ``--trajectory`` and ``--samples`` in ``--length-unit``, and
    warnings about it (see :func:`parse_trajectory`)."""
    if args.samples is not None and args.samples < 2:
        raise UsageError(f"--samples must be at least 2, got {args.samples}")
    return parse_trajectory(args.trajectory, design, args.samples, args.length_unit)


def parse_trajectory(spec: str, design, samples: int | None = None, length_unit: str = "mm"):
    """The trajectory named by a SPEC string (see ``SPEC_HELP``) and warnings about it.

    Returns (:class:`~hybridpm.kinematics.trajectory.Trajectory`, list of str); a bad spec or
    an unreadable file is a :class:`UsageError`.  See
    :func:`hybridpm.kinematics.trajectory_spec.parse_spec`.
    """
    try:
        return parse_spec(spec, design, samples, length_unit)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def _run_dynamics(args) -> int:

    design = design_from(args)
    scale = length_scale(args.length_unit)
    traj, notes = trajectory_from(args, design)
    mass = massprops_from(args, design)
    limits = ActuatorLimits(
        args.max_torque, args.max_force, args.max_motor_speed, args.max_piston_speed
    )
    result = inverse_dynamics(design, mass, traj, scale, args.method)
    exceeded = check_actuators(result, limits)
    reach = reachability(design, traj.poses)
    bad = np.flatnonzero(~reach.ok)
    inverse_condition = np.atleast_1d(conditioning(design, traj.poses)[0])
    worst = int(np.argmin(inverse_condition))

    peaks, speeds = result.peak_efforts, result.peak_rates
    t_eff = result.times[np.argmax(np.abs(result.efforts), axis=0)]
    t_rate = result.times[np.argmax(np.abs(result.rates), axis=0)]
    payload = {
        "peak_torque_Nm": peaks[:3].tolist(),
        "peak_force_N": peaks[3:].tolist(),
        "peak_motor_speed_rad_s": speeds[:3].tolist(),
        "peak_piston_speed_m_s": speeds[3:].tolist(),
        "peak_effort_time_s": t_eff.tolist(),
        "peak_speed_time_s": t_rate.tolist(),
        "samples": len(traj),
        "duration_s": float(traj.times[-1] - traj.times[0]),
        "method": args.method,
        "reachable": not bad.size,
        "exceedances": [e.as_dict() for e in exceeded],
        "warnings": notes,
    }
    lines = [
        f"{len(traj)} samples over {payload['duration_s']:.6g} s ({args.method})",
        f"{'actuator':<10}{'peak effort':>16}{'at t (s)':>11}{'peak speed':>18}{'at t (s)':>11}",
    ]
    for k, name in enumerate(ACTUATOR_NAMES):
        unit, speed_unit = ("N m", "rad/s") if k < 3 else ("N", "m/s")
        lines.append(
            f"{name:<10}{peaks[k]:>12.6g} {unit:<3}{t_eff[k]:>11.4g}"
            f"{speeds[k]:>12.6g} {speed_unit:<5}{t_rate[k]:>11.4g}"
        )
    if bad.size:
        first = bad[0]
        payload["unreachable_from_s"] = float(traj.times[first])
        lines.append(
            f"warning: {bad.size} samples outside the limits, first at t = {traj.times[first]:.6g} s: "
            + "; ".join(reach.reasons(first))
        )
    payload["min_inverse_condition"] = float(inverse_condition[worst])
    if inverse_condition[worst] < _NEAR_SINGULAR:
        lines.append(
            f"warning: near a singularity at t = {traj.times[worst]:.6g} s (inverse condition "
            f"number {inverse_condition[worst]:.3g}): efforts grow without bound there"
        )
    lines += notes + [f"limit exceeded: {e}" for e in exceeded]
    if args.csv:
        _write_csv(args.csv, traj, result, args.length_unit)
    emit(payload, args.json, "\n".join(lines))
    return 1 if exceeded else 0


def _write_csv(path: str, traj, result, unit: str) -> None:
    """One row per sample: time, pose, efforts, actuator positions and speeds."""
    header = ["time_s"] + [f"{c}_{unit}" for c in "xyz"] + ["roll_deg", "pitch_deg", "yaw_deg"]
    header += [f"torque_{k}_Nm" for k in (1, 2, 3)] + [f"force_{k}_N" for k in (1, 2, 3)]
    header += [f"motor_{k}_rad" for k in (1, 2, 3)] + [f"piston_{k}_m" for k in (1, 2, 3)]
    header += [f"motor_speed_{k}_rad_s" for k in (1, 2, 3)] + [
        f"piston_speed_{k}_m_s" for k in (1, 2, 3)
    ]
    poses = traj.poses.copy()
    poses[:, 3:] = np.degrees(poses[:, 3:])
    table = np.column_stack([result.times, poses, result.efforts, result.positions, result.rates])
    try:
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(table.tolist())
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror or exc}") from None
