"""The ``hybridpm`` command line: one sub-command per job.

Sub-commands are registered by the ``register(subparsers)`` functions of their modules,
listed in ``REGISTRARS``.  Bad input gives a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys

from . import (
    calibration,
    dynamics,
    kinematics,
    motion,
    optimize,
    serve,
    simulate,
    stiffness,
    synthesis,
    tolerance,
    workspace,
)
from .common import Parser, UsageError

REGISTRARS = [
    kinematics.register,
    serve.register,
    synthesis.register,
    dynamics.register,
    workspace.register,
    calibration.register,
    motion.register,
    tolerance.register,
    simulate.register,
    optimize.register,
    stiffness.register,
]


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command."""
    parser = Parser(prog="hybridpm", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for register in REGISTRARS:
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
