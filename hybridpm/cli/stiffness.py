"""``hybridpm stiffness``: the stiffness matrix, principal stiffnesses and the deflection
under a load of one commanded pose."""

from __future__ import annotations

import argparse
import math

import numpy as np

from ..analysis.compliance import singular_directions
from ..analysis.elastic import ActuatorStiffness, PlatformLoad
from ..analysis.stiffness_views import stiffness_readout
from ..dynamics.massprops import MassProperties
from ..kinematics.inverse import reachability
from ..model.legs import ACTUATOR_NAMES, MOTOR_LEGS
from ..model.pose import rotation_matrix
from ..model.units import length_scale
from .common import (
    UsageError,
    add_design_arguments,
    add_length_unit_argument,
    add_payload_offset_argument,
    design_from,
    emit,
    pose_from_degrees,
)

EPILOG = """\
Lengths (pose, payload offset, force point) are in the design unit (--length-unit, mm by
default), angles in degrees.  The actuators are springs: motors of torsional stiffness
K_THETA (N m/rad), pistons of axial stiffness K_P (N/m).  The platform's weight (--mass, a
uniform triangular plate through the outer anchors, as for "dynamics"), a point payload and
a tool force make the load; without them the platform is unloaded.  The actuators are
commanded to the pose, the load moves the platform to its equilibrium: the stiffness
matrix is that of the loaded equilibrium, in SI with rows and columns dp_x, dp_y, dp_z (m),
dphi_x, dphi_y, dphi_z (rad, rotation vector in the base frame).

Exit code 1 at a singular pose (said which and along what), 2 on bad input.

example:
  hybridpm stiffness --inner-radius 1000 --outer-radius 1500 --stroke 2000 \\
      --pose 0 0 2000 0 0 10 --motor-stiffness 4e8 --piston-stiffness 1e8 \\
      --mass 150 --payload 50 --payload-offset 0 0 100 --force 0 500 0 --at 0 0 300 --json"""


def register(sub) -> None:
    """Add the ``stiffness`` sub-command to the ``hybridpm`` parser."""
    p = sub.add_parser(
        "stiffness",
        help="stiffness matrix and deflection of the platform under a load",
        description="Stiffness of the platform held by elastic actuators (SI results).",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_design_arguments(p)
    p.add_argument(
        "--pose",
        type=float,
        nargs=6,
        required=True,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="commanded pose (design unit, degrees)",
    )
    p.add_argument("--motor-stiffness", type=float, required=True, metavar="K_THETA")
    p.add_argument("--piston-stiffness", type=float, required=True, metavar="K_P")
    p.add_argument("--mass", type=float, default=None, metavar="KG", help="platform mass")
    p.add_argument("--payload", type=float, default=None, metavar="KG", help="point payload")
    add_payload_offset_argument(p)
    p.add_argument(
        "--force", type=float, nargs=3, metavar=("FX", "FY", "FZ"), help="tool force, N, base frame"
    )
    p.add_argument(
        "--at",
        type=float,
        nargs=3,
        metavar=("X", "Y", "Z"),
        help="where the force acts, platform frame (design unit; default the origin)",
    )
    add_length_unit_argument(p)
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_run_stiffness)


def _finite(name: str, values) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if not np.all(np.isfinite(arr)):
        raise UsageError(f"{name} must be finite")
    return arr


def _load(args, design, scale: float) -> tuple[PlatformLoad, list[str]]:
    """The load of the options and its description."""
    if args.payload is not None and args.mass is None:
        raise UsageError("--payload needs --mass (the platform's own mass; 0 for none)")
    if args.at is not None and args.force is None:
        raise UsageError("--at needs --force")
    load, parts = PlatformLoad(), []
    if args.mass is not None:
        payload = 0.0 if args.payload is None else args.payload
        offset = _finite("--payload-offset", args.payload_offset) * scale
        mass = MassProperties.uniform(
            args.mass, design.platform_outer * scale, payload=payload, payload_com=offset
        )
        load = PlatformLoad.weight(mass)
        parts.append(f"weight of {args.mass:g} kg platform + {payload:g} kg payload")
    if args.force is not None:
        at = np.zeros(3) if args.at is None else _finite("--at", args.at)
        load = load + PlatformLoad.force(_finite("--force", args.force), at * scale)
        parts.append(
            f"force ({', '.join(f'{v:g}' for v in args.force)}) N at ({', '.join(f'{v:g}' for v in at)})"
        )
    return load, parts


def _vector(values, digits: int = 4) -> str:
    values = np.asarray(values, dtype=float)
    # Rounding noise of a unit direction shows as 0.
    shown = np.where(np.abs(values) < 1e-12 * np.nanmax(np.abs(values), initial=1.0), 0.0, values)
    return "(" + ", ".join(f"{v:.{digits}g}" for v in shown) + ")"


def _singular_lines(sd, length: float) -> list[str]:
    lines = [f"singular pose ({sd.kind})"]
    if sd.compliant is not None:
        lines.append(
            "  infinite compliance: the platform moves with every actuator locked along "
            f"dp {_vector(sd.compliant[:3])} m, dphi {_vector(sd.compliant[3:])} rad "
            f"(|dp|^2 + ({length:g} m dphi)^2 = 1)"
        )
    for motor, n in sd.rigid.items():
        leg = int(MOTOR_LEGS[motor]) + 1
        lines.append(
            f"  infinite stiffness: leg {leg} lies on the axis of {ACTUATOR_NAMES[motor]}, so its "
            f"anchor cannot move along {_vector(n)} and the motor turns freely"
        )
    return lines


def _run_stiffness(args) -> int:
    design = design_from(args)
    scale = length_scale(args.length_unit)
    pose = pose_from_degrees(args.pose, design)
    for name in ("motor_stiffness", "piston_stiffness"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            raise UsageError(
                f"--{name.replace('_', '-')} must be a finite number > 0, got {value:g}"
            )
    actuators = ActuatorStiffness(motor=args.motor_stiffness, piston=args.piston_stiffness)
    load, parts = _load(args, design, scale)
    loaded = not load.is_zero
    readout = stiffness_readout(design, pose, actuators, load if loaded else None, scale)
    sd = singular_directions(design, pose, scale)
    reach = reachability(design, pose)
    c = readout.compliance
    payload = {
        "stiffness": readout.stiffness,
        "min_translational_stiffness_N_per_m": readout.min_translational,
        "min_rotational_stiffness_Nm_per_rad": readout.min_rotational,
        "principal_translational_stiffness_N_per_m": c.translational_stiffness,
        "translational_directions": c.translational_directions.T,
        "principal_rotational_stiffness_Nm_per_rad": c.rotational_stiffness,
        "rotational_directions": c.rotational_directions.T,
        "singularity": sd.kind,
        "infinite_compliance_direction": sd.compliant,
        "infinite_stiffness_directions": {ACTUATOR_NAMES[m]: n for m, n in sd.rigid.items()},
        "reachable": bool(reach.ok[0]),
        "loaded": loaded,
    }
    if loaded:
        payload["load_wrench"] = load.wrench(rotation_matrix(pose[None]))[0]
        payload["deflection_linear"] = readout.deflection_linear
        payload["deflection"] = readout.deflection
        payload["deflection_difference"] = readout.deflection - readout.deflection_linear
    lines = [
        f"hybrid at pose {_vector(args.pose, 6)} ({args.length_unit}, deg), "
        + ("load: " + "; ".join(parts) if loaded else "unloaded"),
        "stiffness matrix (SI; rows and columns dp_x dp_y dp_z in m, dphi_x dphi_y dphi_z in rad):",
        *("  " + " ".join(f"{v:11.4e}" for v in row) for row in readout.stiffness),
        f"translational stiffness (N/m), weakest first: {_vector(c.translational_stiffness)}; "
        f"weakest along {_vector(c.translational_directions[:, 0], 3)}",
        f"rotational stiffness (N m/rad), weakest first: {_vector(c.rotational_stiffness)}; "
        f"weakest about {_vector(c.rotational_directions[:, 0], 3)}",
    ]
    if loaded:
        for label, x in (("exact", readout.deflection), ("linear", readout.deflection_linear)):
            lines.append(f"deflection, {label}: dp {_vector(x[:3])} m, dphi {_vector(x[3:])} rad")
        lines.append(
            f"exact - linear: {_vector(readout.deflection - readout.deflection_linear, 3)}"
        )
    if not reach.ok[0]:
        lines.append("warning: the pose is outside the limits: " + "; ".join(reach.reasons(0)))
    singular = sd.kind != "none"
    if sd.compliant is not None:
        # Infinite compliance along the locked motion: its parts have no stiffness.
        length = design.characteristic_length * scale
        for key, part in (
            ("min_translational_stiffness_N_per_m", sd.compliant[:3]),
            ("min_rotational_stiffness_Nm_per_rad", length * sd.compliant[3:]),
        ):
            if np.linalg.norm(part) > 1e-9:
                payload[key] = 0.0
    if singular:
        lines += _singular_lines(sd, design.characteristic_length * scale)
    elif loaded and not np.all(np.isfinite(readout.deflection)):
        lines.append("the loaded equilibrium was not found")
    emit(payload, args.json, "\n".join(lines))
    return 1 if singular or (loaded and not np.all(np.isfinite(readout.deflection))) else 0
