"""``hybridpm export-mjcf`` and ``hybridpm simulate``: the MuJoCo model and closed-loop runs.

The MuJoCo modules are imported when a command runs, not when the command line starts:
``import mujoco`` alone takes most of a second.
"""

from __future__ import annotations

import argparse
import csv
import math

import numpy as np

from ..model.legs import ACTUATOR_NAMES
from ..model.units import (
    actuators_from_display,
    actuators_to_display,
    length_scale,
    pose_to_display,
)
from .common import (
    UsageError,
    add_design_arguments,
    add_mass_arguments,
    design_from,
    emit,
    massprops_from,
)
from .dynamics import SPEC_HELP, add_trajectory_arguments, trajectory_from

#: Platform mass (kg) when --mass is not given.
DEFAULT_MASS = 100.0

EXPORT_HELP = """\
The file is MJCF in SI units (metres, kg) with the meshes written into it; it loads with
mujoco.MjModel.from_xml_path and in MuJoCo's viewer (python -m mujoco.viewer --mjcf FILE).
Actuators: motor1..motor3 (torques, N m) then piston1..piston3 (forces, N); their joints
read hybridpm's actuator values (motor angles in rad, pi/2 at home; piston lengths in m);
the platform body is "platform" and qpos0 is the reset pose.  Massless legs become light
stand-in bodies (MuJoCo needs mass on every moving body).

example:
  hybridpm export-mjcf --inner-radius 1000 --outer-radius 1500 --stroke 2000 \\
      --mass 100 --payload 20 --payload-offset 0 0 100 -o machine.xml"""

SIMULATE_HELP = (
    """\
Controllers (e, edot: actuator errors; M0: inertia factors at the reset pose):
  computed-torque   inverse dynamics as feedforward + diag(M0) (kp e + kd edot)
  pd                diag(M0) (kp e + kd edot) alone
  feedforward       inverse dynamics alone (open loop)
kp in 1/s^2 and kd in 1/s (one value or six); the defaults 900 and 60 make each loop a
critically damped 30 rad/s.  The motors need about 395 N m for the example below, so 380 N m
saturates them.  Exit code 1 when an actuator saturated or the simulation diverged, 2 on
bad input.

example:
  hybridpm simulate --inner-radius 1000 --outer-radius 1500 --stroke 2000 \\
      --trajectory circle:200:2 --max-torque 380

"""
    + SPEC_HELP
)


def register(sub) -> None:
    """Add the ``export-mjcf`` and ``simulate`` sub-commands."""
    ex = sub.add_parser(
        "export-mjcf",
        help="write the design's MuJoCo model (MJCF)",
        description="Write the MuJoCo model of a design as one MJCF file.",
        epilog=EXPORT_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_design_arguments(ex)
    add_mass_arguments(ex, DEFAULT_MASS)
    _add_limits(ex)
    ex.add_argument("-o", "--output", required=True, metavar="FILE", help="the .xml file")
    ex.set_defaults(run=_run_export)

    p = sub.add_parser(
        "simulate",
        help="closed-loop motion of the machine in MuJoCo",
        description="Track a trajectory with a controller on the design's MuJoCo model.",
        epilog=SIMULATE_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_design_arguments(p)
    add_mass_arguments(p, DEFAULT_MASS)
    add_trajectory_arguments(p)
    p.add_argument(
        "--controller", choices=("computed-torque", "pd", "feedforward"), default="computed-torque"
    )
    p.add_argument("--kp", type=float, nargs="+", metavar="KP", help="1/s^2 (default 900)")
    p.add_argument("--kd", type=float, nargs="+", metavar="KD", help="1/s (default 60)")
    _add_limits(p)
    p.add_argument(
        "--rate",
        type=float,
        default=1000.0,
        metavar="HZ",
        help="rate of the recorded samples (default 1000); the controller acts at every "
        "physics step, at most 1 ms long",
    )
    p.add_argument(
        "--noise",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("DEG", "LEN"),
        help="noise (standard deviation) of the motor and piston readings",
    )
    p.add_argument(
        "--rate-noise",
        type=float,
        nargs=2,
        default=(0.0, 0.0),
        metavar=("DEG_S", "LEN_S"),
        help="noise of the measured motor and piston rates, per second",
    )
    p.add_argument("--seed", type=int, default=None, help="seed of the noise")
    p.add_argument("--json", action="store_true")
    p.add_argument("--csv", metavar="FILE", help="write the time series to FILE")
    p.set_defaults(run=_run_simulate)


def _add_limits(p) -> None:
    p.add_argument("--max-torque", type=float, default=math.inf, metavar="NM")
    p.add_argument("--max-force", type=float, default=math.inf, metavar="N")


def _gains(args) -> dict:
    """The gains given, as keyword arguments of the simulation."""
    out = {}
    for name in ("kp", "kd"):
        values = getattr(args, name)
        if values is None:
            continue
        if len(values) not in (1, 6):
            raise UsageError(f"--{name} takes one value or six, got {len(values)}")
        out[name] = np.asarray(values, dtype=float)
    return out


def _noise(angle_deg: float, length: float) -> np.ndarray:
    return actuators_from_display([angle_deg] * 3 + [length] * 3)


def _run_export(args) -> int:
    from ..dynamics.mjcf import STAND_IN_FRACTION, build_model, load_model  # mujoco: slow

    design = design_from(args)
    massprops = massprops_from(args, design)
    model = build_model(
        design,
        massprops,
        args.length_unit,
        max_torque=args.max_torque,
        max_force=args.max_force,
    )
    try:
        model.write(args.output)
    except OSError as exc:
        raise UsageError(f"cannot write {args.output}: {exc.strerror or exc}") from None
    loaded = load_model(args.output)
    lines = [
        f"wrote {args.output}: MuJoCo model (SI units, meshes included), "
        f"{loaded.nbody - 1} bodies, {loaded.nq} qpos, actuators "
        + ", ".join(loaded.actuator(k).name for k in range(loaded.nu))
    ]
    if model.stand_in:
        mass = model.massprops.rod.mass
        lines.append(
            f"massless leg bodies replaced by stand-ins of {mass:.4g} kg each "
            f"({STAND_IN_FRACTION:g} of the moving mass)"
        )
    print("\n".join(lines))
    return 0


def _run_simulate(args) -> int:
    from ..dynamics.simulate import Simulation  # mujoco: slow

    design = design_from(args)
    traj, notes = trajectory_from(args, design)
    sim = Simulation(
        design,
        massprops_from(args, design),
        traj,
        controller=args.controller,
        **_gains(args),
        max_torque=args.max_torque,
        max_force=args.max_force,
        position_noise=_noise(*args.noise),
        rate_noise=_noise(*args.rate_noise),
        seed=args.seed,
        rate=args.rate,
        length_unit=args.length_unit,
    )
    result = sim.run()
    to_mm = length_scale(args.length_unit) / length_scale("mm")
    peaks = result.peak_efforts
    diverged = any(e.kind == "diverged" for e in result.events)
    payload = {
        "max_position_error_mm": result.max_position_error * to_mm,
        "max_orientation_error_deg": math.degrees(result.max_orientation_error),
        "peak_torque_Nm": peaks[:3].tolist(),
        "peak_force_N": peaks[3:].tolist(),
        "realtime_factor": result.realtime_factor,
        "saturated": result.saturated,
        "max_constraint_gap_mm": float(np.max(result.constraint_gap)) * to_mm,
        "controller": args.controller,
        "samples": len(result),
        "duration_s": result.duration,
        "complete": result.complete,
        "events": [e.as_dict() for e in result.events],
        "warnings": notes,
        "written": [],
    }
    lines = [
        f"{args.controller}: {result.duration:.6g} s simulated, {len(result)} samples "
        f"{1e3 / args.rate:.4g} ms apart, {result.realtime_factor:.3g} x real time",
        f"max position error {payload['max_position_error_mm']:.4g} mm, max orientation error "
        f"{payload['max_orientation_error_deg']:.4g} deg, widest spherical-joint gap "
        f"{payload['max_constraint_gap_mm']:.3g} mm",
        "peak efforts: "
        + ", ".join(
            f"{name} {peaks[k]:.6g} {'N m' if k < 3 else 'N'}"
            for k, name in enumerate(ACTUATOR_NAMES)
        ),
    ]
    lines += [f"{e.kind}: {e.message}" for e in result.events] + notes
    if args.csv:
        _write_csv(args.csv, result, args.length_unit)
        payload["written"].append(args.csv)
        lines.append(f"wrote {args.csv} ({len(result)} samples)")
    emit(payload, args.json, "\n".join(lines))
    return 1 if result.saturated or diverged else 0


def _write_csv(path: str, result, unit: str) -> None:
    """One row per control step: time, commanded and simulated poses, errors, actuators and
    efforts (lengths in the design unit, angles in degrees)."""
    pose_names = [f"{c}_{unit}" for c in "xyz"] + ["roll_deg", "pitch_deg", "yaw_deg"]
    act_names = [f"motor_{k}_deg" for k in (1, 2, 3)] + [f"piston_{k}_{unit}" for k in (1, 2, 3)]
    header = (
        ["time_s"] + [f"commanded_{n}" for n in pose_names] + [f"simulated_{n}" for n in pose_names]
    )
    header += [f"position_error_{unit}", "orientation_error_deg"]
    header += [f"commanded_{n}" for n in act_names] + [f"simulated_{n}" for n in act_names]
    header += [f"torque_{k}_Nm" for k in (1, 2, 3)] + [f"force_{k}_N" for k in (1, 2, 3)]
    header += [f"requested_torque_{k}_Nm" for k in (1, 2, 3)]
    header += [f"requested_force_{k}_N" for k in (1, 2, 3)]
    table = np.column_stack(
        [
            result.times,
            pose_to_display(result.commanded),
            pose_to_display(result.poses),
            result.position_error,
            np.degrees(result.orientation_error),
            actuators_to_display(result.commanded_actuators),
            actuators_to_display(result.actuators),
            result.efforts,
            result.requested,
        ]
    )
    try:
        with open(path, "w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(table.tolist())
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror or exc}") from None
