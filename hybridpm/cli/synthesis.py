"""``hybridpm synth``: structural synthesis of a parallel manipulator (CASSoM)."""

from __future__ import annotations

from ..synthesis.cassom import PLATFORM_SHAPES, Structure, enumerate_structures, synthesize
from .common import UsageError, emit


def register(sub) -> None:
    """Add the ``synth`` sub-command to the ``hybridpm`` parser."""
    synth = sub.add_parser("synth", help="structural synthesis from lambda, DOF and platforms")
    synth.add_argument(
        "--lambda",
        dest="lambda_",
        type=int,
        required=True,
        metavar="LAMBDA",
        help="DOF of the workspace (6 spatial, 3 planar or spherical)",
    )
    synth.add_argument("--dof", type=int, required=True, metavar="W", help="DOF of the mechanism")
    for shape in PLATFORM_SHAPES:
        synth.add_argument(f"--{shape}", type=int, default=None, metavar="N")
    synth.add_argument(
        "--enumerate",
        type=int,
        default=None,
        metavar="MAX_PLATFORMS",
        help="list every valid platform combination of up to MAX_PLATFORMS",
    )
    synth.add_argument("--json", action="store_true")
    synth.set_defaults(run=_run_synth)


def _text(s: Structure) -> str:
    return (
        f"C={s.connections} b={s.branches} b_v={s.vacant_branches} L={s.loops} "
        f"j={s.joints} j_b={s.joints_per_branch}({s.extra_joints})"
    )


def _run_synth(args) -> int:
    counts = {shape: getattr(args, shape) for shape in PLATFORM_SHAPES}
    if args.enumerate is not None:
        given = [f"--{k}" for k, v in counts.items() if v is not None]
        if given:
            raise UsageError(f"--enumerate lists every platform combination; drop {given[0]}")
        found = enumerate_structures(args.lambda_, args.dof, args.enumerate)
        lines = [f"{len(found)} valid structures with at most {args.enumerate} platforms"]
        lines += [
            " ".join(f"{k}={getattr(s, k)}" for k in PLATFORM_SHAPES) + ": " + _text(s)
            for s in found
        ]
        if args.json:
            emit([s.as_dict() for s in found], True, "")
        else:
            print("\n".join(lines))
        return 0
    s = synthesize(args.lambda_, args.dof, **{k: v or 0 for k, v in counts.items()})
    per_branch = (
        f"{s.joints_per_branch + 1} joints on {s.extra_joints} branches and "
        f"{s.joints_per_branch} on {s.branches - s.extra_joints}"
    )
    text = "\n".join(
        [
            f"platforms B = {s.platforms} with N = {s.platform_joints} joints ({s.classification})",
            f"connections C = {s.connections}",
            f"branches b = {s.branches} (vacant b_v = {s.vacant_branches})",
            f"loops L = {s.loops}",
            f"joints j = {s.joints}: j_b = {s.joints_per_branch}({s.extra_joints}), {per_branch}",
        ]
    )
    emit(s.as_dict(), args.json, text)
    return 0
