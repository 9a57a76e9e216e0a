"""``hybridpm dynamics``: actuator efforts and speeds for a platform trajectory."""

from __future__ import annotations

import argparse
import csv
import math

import numpy as np

from ..dynamics.actuator_limits import ActuatorLimits, check_actuators
from ..dynamics.inverse import inverse_dynamics
from ..dynamics.massprops import MassProperties
from ..io.ikd import read_ikd
from ..kinematics import trajectory as tr
from ..kinematics.inverse import reachability
from ..kinematics.jacobian import conditioning
from ..model.legs import ACTUATOR_NAMES
from ..model.units import length_scale
from .common import (
    UsageError,
    add_design_arguments,
    add_length_unit_argument,
    add_payload_offset_argument,
    design_from,
    emit,
)

SPEC_HELP = """\
trajectory SPEC (lengths in the design unit, angles in degrees, times in s; every motion
but quintic and file is about the reset pose (0, 0, stroke, 0, 0, 0)):
  rest:T                         at rest for T s
  quintic:X,Y,Z,R,P,W:T          rest to rest from the reset pose to pose X..W in T s
  quintic:X,Y,Z,R,P,W:X,Y,Z,R,P,W:T
                                 rest to rest between two poses
  circle:RADIUS:PERIOD[:TURNS]   horizontal circle of the platform origin, TURNS (default 1)
  sine:COORD:AMPL:FREQ:T         COORD (x y z roll pitch yaw) + AMPL sin(2 pi FREQ t), T s
  file:PATH                      a recorded .ikd file (time and pose columns)

Efforts are motor torques (N m) and piston forces (N), positive towards increasing motor
angle and piston length; speeds are rad/s and m/s.  Exit code 1 when a --max-* limit is
exceeded, 2 on bad input."""

_DEFAULT_SAMPLES = 501
#: Inverse condition number of the homogeneous Jacobian below which the output warns.
_NEAR_SINGULAR = 1e-3


def register(sub) -> None:
    """Add the ``dynamics`` sub-command to the ``hybridpm`` parser."""

    p = sub.add_parser(
        "dynamics",
        help="actuator torques, forces and speeds along a trajectory",
        description="Inverse dynamics along a platform trajectory (SI results).",
        epilog=SPEC_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_design_arguments(p, stroke_required=True)
    add_length_unit_argument(p)
    p.add_argument(
        "--mass",
        type=float,
        required=True,
        metavar="KG",
        help="platform mass, a uniform triangular plate through the outer anchors",
    )
    p.add_argument("--payload", type=float, default=0.0, metavar="KG", help="point payload mass")
    add_payload_offset_argument(p)
    p.add_argument(
        "--motor-inertia",
        type=float,
        default=0.0,
        metavar="KGM2",
        help="inertia of each rotating input link about its motor axis",
    )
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
    p.add_argument("--trajectory", required=True, metavar="SPEC", help="see below")
    p.add_argument(
        "--samples",
        type=int,
        default=None,
        metavar="N",
        help=f"samples of the motion (default {_DEFAULT_SAMPLES}; for file: the recorded ones)",
    )
    p.add_argument("--method", choices=("newton-euler", "lagrange"), default="newton-euler")
    p.add_argument("--max-torque", type=float, default=math.inf, metavar="NM")
    p.add_argument("--max-force", type=float, default=math.inf, metavar="N")
    p.add_argument("--max-motor-speed", type=float, default=math.inf, metavar="RAD_S")
    p.add_argument("--max-piston-speed", type=float, default=math.inf, metavar="M_S")
    p.add_argument("--json", action="store_true")
    p.add_argument("--csv", metavar="FILE", help="write the time series to FILE")
    p.set_defaults(run=_run_dynamics)


def _number(text: str, what: str, spec: str) -> float:

    try:
        value = float(text)
    except ValueError:
        raise UsageError(
            f"bad --trajectory {spec!r}: {what} must be a number, got {text!r}"
        ) from None
    if not math.isfinite(value):
        raise UsageError(f"bad --trajectory {spec!r}: {what} must be finite")
    return value


def _spec_pose(text: str, spec: str) -> np.ndarray:

    parts = text.split(",")
    if len(parts) != 6:
        raise UsageError(
            f"bad --trajectory {spec!r}: a pose needs 6 comma-separated numbers X,Y,Z,ROLL,PITCH,YAW, got {text!r}"
        )
    pose = np.array([_number(v, "a pose value", spec) for v in parts])
    pose[3:] = np.radians(pose[3:])
    return pose


def parse_trajectory(spec: str, design, samples: int | None = None, length_unit: str = "mm"):
    """The trajectory named by a SPEC string (see ``SPEC_HELP``) and warnings about it.

    Returns (:class:`~hybridpm.trajectory.Trajectory`, list of str).  Lengths of the spec are
    in ``length_unit``, like the design; a recorded file is converted from its millimetres.
    """

    kind, _, rest = spec.partition(":")
    if kind == "file":
        if not rest:
            raise UsageError(f"bad --trajectory {spec!r}: file needs a PATH")
        return _recorded(rest, design, samples, length_unit)
    fields = rest.split(":") if rest else []
    shapes = {"rest": (1,), "quintic": (2, 3), "circle": (2, 3), "sine": (4,)}
    if kind not in shapes:
        raise UsageError(
            f"bad --trajectory {spec!r}: unknown kind {kind!r}; use rest, quintic, circle, sine or file"
        )
    if len(fields) not in shapes[kind]:
        counts = " or ".join(str(c) for c in shapes[kind])
        raise UsageError(
            f"bad --trajectory {spec!r}: {kind} takes {counts} ':'-separated fields, got {len(fields)}"
        )
    n = _DEFAULT_SAMPLES if samples is None else samples
    try:
        return _generated(kind, fields, spec, design.reset_pose, n), []
    except ValueError as exc:
        raise UsageError(f"bad --trajectory {spec!r}: {exc}") from None


def _generated(kind: str, fields: list[str], spec: str, home: np.ndarray, n: int):
    if kind == "rest":
        return tr.hold(home, _number(fields[0], "T", spec), n)
    if kind == "quintic":
        poses = [_spec_pose(f, spec) for f in fields[:-1]]
        start, goal = (home, poses[0]) if len(poses) == 1 else poses
        return tr.quintic(start, goal, _number(fields[-1], "T", spec), n)
    if kind == "circle":
        turns = _number(fields[2], "TURNS", spec) if len(fields) == 3 else 1.0
        radius, period = _number(fields[0], "RADIUS", spec), _number(fields[1], "PERIOD", spec)
        return tr.circle(home, radius, period, n, turns)
    amplitude = _number(fields[1], "AMPL", spec)
    if fields[0] in tr.COORDINATES[3:]:
        amplitude = math.radians(amplitude)
    frequency, duration = _number(fields[2], "FREQ", spec), _number(fields[3], "T", spec)
    return tr.sine(home, fields[0], amplitude, frequency, duration, n)


def _recorded(path: str, design, samples: int | None, length_unit: str):
    """A trajectory through the poses of an ``.ikd`` file (which holds millimetres)."""

    try:
        record = read_ikd(path)
    except OSError as exc:
        raise UsageError(f"cannot read {path}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise UsageError(f"{path}: {exc}") from None
    to_unit = length_scale("mm") / length_scale(length_unit)
    poses = record.poses
    poses[:, :3] *= to_unit
    notes = []
    given = np.array([design.inner_radius, design.outer_radius, design.stroke])
    recorded = np.array([record.inner_radius, record.outer_radius, record.stroke]) * to_unit
    if not np.allclose(given, recorded, rtol=1e-9):
        notes.append(
            f"warning: {path} was recorded with radii {record.inner_radius:g}, "
            f"{record.outer_radius:g} mm and stroke {record.stroke:g} mm, not the ones given"
        )
    try:
        return tr.from_samples(record.times, poses, samples), notes
    except ValueError as exc:
        raise UsageError(f"{path}: {exc}") from None


def _run_dynamics(args) -> int:

    if args.samples is not None and args.samples < 2:
        raise UsageError(f"--samples must be at least 2, got {args.samples}")
    design = design_from(args)
    scale = length_scale(args.length_unit)
    traj, notes = parse_trajectory(args.trajectory, design, args.samples, args.length_unit)
    mass = MassProperties.uniform(
        args.mass,
        design.platform_outer * scale,
        payload=args.payload,
        payload_com=np.asarray(args.payload_offset) * scale,
        motor_inertia=args.motor_inertia,
        rod_mass=args.rod_mass,
        gravity=args.gravity,
    )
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
