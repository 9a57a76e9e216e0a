"""The ``hybridpm`` command line: one sub-command per job.

Sub-commands are registered by ``register(subparsers)`` functions of their modules, listed
in ``_REGISTRARS``.  Bad input gives a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .cli_dynamics import register as register_dynamics
from .cli_synthesis import register as register_synthesis
from .cli_workspace import register as register_workspace
from .design import Design


class UsageError(Exception):
    """Bad command-line input: reported in one line with exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage dump
        raise UsageError(message)


def add_design_arguments(parser: argparse.ArgumentParser, stroke_required: bool = False) -> None:
    """The construction options shared by the sub-commands."""
    parser.add_argument("--inner-radius", type=float, required=True, metavar="RA")
    parser.add_argument("--outer-radius", type=float, required=True, metavar="RB")
    parser.add_argument("--stroke", type=float, required=stroke_required, default=None, metavar="S")


def design_from(args: argparse.Namespace) -> Design:
    """The Design named by the construction options (ValueError on bad values)."""
    kwargs = {"inner_radius": args.inner_radius, "outer_radius": args.outer_radius}
    if args.stroke is not None:
        kwargs["stroke"] = args.stroke
    return Design(**kwargs)


def emit(payload: dict, as_json: bool, text: str) -> None:
    """Print ``payload`` as JSON or ``text`` for people."""
    print(json.dumps(payload) if as_json else text)


def fmt(values) -> str:
    """Numbers joined for a readable line."""
    return " ".join(f"{v:.6f}" for v in np.atleast_1d(values))


def _register_kinematics(sub) -> None:
    ik = sub.add_parser("ik", help="actuator values for a pose")
    add_design_arguments(ik)
    ik.add_argument(
        "--pose",
        type=float,
        nargs=6,
        required=True,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
    )
    ik.add_argument("--json", action="store_true")
    ik.set_defaults(run=_run_ik)

    fk = sub.add_parser("fk", help="platform pose for actuator values")
    add_design_arguments(fk)
    fk.add_argument("--motors", type=float, nargs=3, required=True, metavar=("M1", "M2", "M3"))
    fk.add_argument("--pistons", type=float, nargs=3, required=True, metavar=("P1", "P2", "P3"))
    fk.add_argument("--guess", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"))
    fk.add_argument("--all", action="store_true", help="every assembly mode found")
    fk.add_argument("--json", action="store_true")
    fk.set_defaults(run=_run_fk)


def _pose_from_degrees(values) -> np.ndarray:
    pose = np.array(values, dtype=float)
    if not np.all(np.isfinite(pose)):
        raise UsageError("pose values must be finite")
    pose[3:] = np.radians(pose[3:])
    return pose


def _pose_to_degrees(pose) -> list[float]:
    out = np.array(pose, dtype=float)
    out[3:] = np.degrees(out[3:])
    return [float(v) for v in out]


def _run_ik(args) -> int:
    from .kinematics import inverse_kinematics, reachability

    design = design_from(args)
    pose = _pose_from_degrees(args.pose)
    act = inverse_kinematics(design, pose)
    reach = reachability(design, pose)
    motors = [float(v) for v in np.degrees(act[:3])]
    pistons = [float(v) for v in act[3:]]
    ok = bool(reach.ok[0])
    lines = [f"motors (deg): {fmt(motors)}", f"pistons: {fmt(pistons)}"]
    lines.append("reachable" if ok else "unreachable: " + "; ".join(reach.reasons(0)))
    emit({"motors_deg": motors, "pistons": pistons, "reachable": ok}, args.json, "\n".join(lines))
    return 0


def _run_fk(args) -> int:
    from .forward import forward_kinematics

    design = design_from(args)
    act = np.concatenate([np.radians(args.motors), args.pistons])
    if not np.all(np.isfinite(act)):
        raise UsageError("actuator values must be finite")
    guess = None if args.guess is None else _pose_from_degrees(args.guess)
    if args.all:
        res = forward_kinematics(design, act, guess, all_modes=True)
        poses = [_pose_to_degrees(p) for p in res.pose]
        text = f"{len(poses)} assembly modes\n" + "\n".join(fmt(p) for p in poses)
        emit({"poses": poses, "converged": bool(len(poses))}, args.json, text)
        return 0 if poses else 1
    res = forward_kinematics(design, act, guess)
    pose = _pose_to_degrees(res.pose) if res.converged else None
    payload = {
        "pose": pose,
        "converged": res.converged,
        "iterations": res.iterations,
        "residual": res.residual,
        "status": res.status,
    }
    text = (
        f"pose (x y z roll pitch yaw, deg): {fmt(pose)}"
        if res.converged
        else f"no solution: {res.status}"
    ) + f"\niterations {res.iterations}, residual {res.residual:.3g}"
    emit(payload, args.json, text)
    return 0 if res.converged else 1


def _register_serve(sub) -> None:
    serve = sub.add_parser("serve", help="start the browser app")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8080)
    serve.set_defaults(run=_run_serve)


def _run_serve(args) -> int:
    from app.main import serve

    return serve(host=args.host, port=args.port)


_REGISTRARS = [_register_kinematics, _register_serve, register_synthesis, register_dynamics, register_workspace]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hybridpm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for register in _REGISTRARS:
        register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        return args.run(args)
    except (UsageError, ValueError) as exc:
        print(f"hybridpm: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
