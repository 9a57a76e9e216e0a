"""``hybridpm ik`` and ``hybridpm fk``: inverse and forward kinematics of one pose.

With ``--tool`` / ``--pivot`` the poses given and shown are commands in that tool frame
(:mod:`hybridpm.model.toolframe`); the platform pose is shown beside them.
"""

from __future__ import annotations

import argparse

import numpy as np

from ..kinematics.forward import forward_kinematics
from ..kinematics.inverse import inverse_kinematics, reachability
from ..model.design import MAX_LENGTH_RATIO
from ..model.toolframe import commands_from_platform, platform_from_commands
from ..model.units import actuators_from_display, actuators_to_display
from .common import (
    UsageError,
    add_design_arguments,
    add_tool_arguments,
    design_from,
    emit,
    fmt,
    pose_from_degrees,
    pose_to_degrees,
    tool_from,
)

_IK_EPILOG = """\
Motors are shown in degrees, pistons in the design unit.  Exit code 1 for a pose outside
the limits: the text names each violated limit, --json lists them as "violations" (name,
value and allowed [min, max], degrees for angles, the design unit for lengths).

examples:
  hybridpm ik --inner-radius 1500 --outer-radius 2000 --pose 0 1 2796 0 0 0
  hybridpm ik --inner-radius 1000 --outer-radius 1500 --pose -1e2 0 2000 0 0 -5 --json
  hybridpm ik --design machine.json --tool 0 0 150 0 0 0 --pose 0 0 2150 5 0 0 --json"""

_FK_EPILOG = """\
Exit code 1 when no solution is found (the status says why: not converged, singular or
wrong branch).

examples:
  hybridpm fk --inner-radius 1000 --outer-radius 1500 --motors 90 90 90 --pistons 2000 2000 2000
  hybridpm fk --design machine.json --motors 95 88 91 --pistons 1900 2100 2000 --all --json"""


_RAW = argparse.RawDescriptionHelpFormatter


def register(sub) -> None:
    """Add the ``ik`` and ``fk`` sub-commands."""
    ik = sub.add_parser(
        "ik",
        help="actuator values for a pose",
        description="Actuator values for a platform pose (closed-form inverse kinematics) "
        "and whether every actuator and joint is within its limits.",
        epilog=_IK_EPILOG,
        formatter_class=_RAW,
    )
    add_design_arguments(ik)
    add_tool_arguments(ik)
    ik.add_argument(
        "--pose",
        type=float,
        nargs=6,
        required=True,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="platform pose (design unit, degrees)",
    )
    ik.add_argument("--json", action="store_true", help="print JSON")
    ik.set_defaults(run=_run_ik)

    fk = sub.add_parser(
        "fk",
        help="platform pose for actuator values",
        description="The platform pose for actuator values (Newton-Raphson from --guess, "
        "by default a home-like pose); --all lists every assembly mode found.",
        epilog=_FK_EPILOG,
        formatter_class=_RAW,
    )
    add_design_arguments(fk)
    add_tool_arguments(fk)
    fk.add_argument(
        "--motors", type=float, nargs=3, required=True, metavar=("M1", "M2", "M3"), help="degrees"
    )
    fk.add_argument(
        "--pistons",
        type=float,
        nargs=3,
        required=True,
        metavar=("P1", "P2", "P3"),
        help=f"design unit, positive and at most {MAX_LENGTH_RATIO:g} times the outer platform "
        "radius",
    )
    fk.add_argument(
        "--guess",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="start pose (design unit, degrees)",
    )
    fk.add_argument("--all", action="store_true", help="every assembly mode found")
    fk.add_argument("--json", action="store_true", help="print JSON")
    fk.set_defaults(run=_run_fk)


def _run_ik(args) -> int:
    design = design_from(args)
    tool = tool_from(args, design)
    pose = pose_from_degrees(args.pose, design)
    if tool is not None:
        pose = platform_from_commands(tool, pose)
    shown = actuators_to_display(inverse_kinematics(design, pose))
    reach = reachability(design, pose)
    motors = [float(v) for v in shown[:3]]
    pistons = [float(v) for v in shown[3:]]
    ok = bool(reach.ok[0])
    lines = [f"motors (deg): {fmt(motors)}", f"pistons: {fmt(pistons)}"]
    lines.append("reachable" if ok else "unreachable: " + "; ".join(reach.reasons(0)))
    payload = {
        "motors_deg": motors,
        "pistons": pistons,
        "reachable": ok,
        "violations": [v.as_dict() for v in reach.limits(0)],
    }
    if tool is not None:
        payload["platform_pose"] = pose_to_degrees(pose)
        lines.append(f"platform pose (x y z roll pitch yaw, deg): {fmt(payload['platform_pose'])}")
    emit(payload, args.json, "\n".join(lines))
    return 0 if ok else 1


def _run_fk(args) -> int:
    design = design_from(args)
    act = actuators_from_display(np.concatenate([args.motors, args.pistons]))
    if not np.all(np.isfinite(act)):
        raise UsageError("actuator values must be finite")
    tool = tool_from(args, design)
    guess = None if args.guess is None else pose_from_degrees(args.guess, design, "--guess")
    if guess is not None and tool is not None:
        guess = platform_from_commands(tool, guess)

    def shown(platform_pose):
        if tool is None:
            return pose_to_degrees(platform_pose)
        return pose_to_degrees(commands_from_platform(tool, platform_pose))

    if args.all:
        res = forward_kinematics(design, act, guess, all_modes=True)
        poses = [shown(p) for p in res.pose]
        text = f"{len(poses)} assembly modes\n" + "\n".join(fmt(p) for p in poses)
        emit({"poses": poses, "converged": bool(len(poses))}, args.json, text)
        return 0 if poses else 1
    res = forward_kinematics(design, act, guess)
    pose = shown(res.pose) if res.converged else None
    payload = {
        "pose": pose,
        "converged": res.converged,
        "iterations": res.iterations,
        "residual": res.residual,
        "status": res.status,
    }
    if tool is not None:
        payload["platform_pose"] = pose_to_degrees(res.pose) if res.converged else None
    text = (
        f"pose (x y z roll pitch yaw, deg): {fmt(pose)}"
        if res.converged
        else f"no solution: {res.status}"
    ) + f"\niterations {res.iterations}, residual {res.residual:.3g}"
    emit(payload, args.json, text)
    return 0 if res.converged else 1
