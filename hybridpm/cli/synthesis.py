"""``hybridpm synth``: structural synthesis of a parallel manipulator (CASSoM)."""

from __future__ import annotations

import argparse

from ..synthesis.cassom import (
    MAX_DOF,
    MAX_ENUMERATED_PLATFORMS,
    MAX_PLATFORMS,
    PLATFORM_JOINTS,
    PLATFORM_SHAPES,
    Structure,
    enumerate_structures,
    synthesize,
)
from .common import UsageError, emit

_EPILOG = f"""\
At most {MAX_PLATFORMS} platforms in all, a DOF of at most {MAX_DOF}, and --enumerate up to
{MAX_ENUMERATED_PLATFORMS} platforms.  Exit code 2 names every condition of eq. (3.9) that
a specification breaks.

examples:
  hybridpm synth --lambda 6 --dof 6 --quadrilaterals 1 --hexagons 2
  hybridpm synth --lambda 3 --dof 3 --enumerate 3 --json"""


def register(sub) -> None:
    """Add the ``synth`` sub-command to the ``hybridpm`` parser."""
    synth = sub.add_parser(
        "synth",
        help="structural synthesis from lambda, DOF and platforms",
        description="Structural numbers of a parallel manipulator (thesis chapter 3, CASSoM): "
        "connections, branches, loops and joints from the DOF of the workspace and of the "
        "mechanism and the platforms used.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    synth.add_argument(
        "--lambda",
        dest="lambda_",
        type=int,
        required=True,
        metavar="LAMBDA",
        help="DOF of the workspace (6 spatial, 3 planar or spherical)",
    )
    synth.add_argument("--dof", type=int, required=True, metavar="W", help="DOF of the mechanism")
    for shape, joints in zip(PLATFORM_SHAPES, PLATFORM_JOINTS, strict=True):
        synth.add_argument(
            f"--{shape}", type=int, default=None, metavar="N", help=f"platforms of {joints} joints"
        )
    synth.add_argument(
        "--enumerate",
        type=int,
        default=None,
        metavar="MAX_PLATFORMS",
        help="list every valid platform combination of up to MAX_PLATFORMS",
    )
    synth.add_argument("--json", action="store_true", help="print JSON")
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
