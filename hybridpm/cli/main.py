"""The hybridpm command line: one sub-command per job.

Sub-commands are registered by the ``register(subparsers)`` functions of their modules,
listed in ``REGISTRARS``.  Bad input gives a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import PackageNotFoundError, version

from . import (
    calibration,
    dynamics,
    kinematics,
    motion,
    optimize,
    render,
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
    render.register,
]

_EPILOG = """\
Lengths are in the design unit (mm unless --length-unit says otherwise), angles in
degrees.  Exit codes: 0 success, 1 a result that fails (an unreachable pose, no solution,
a limit exceeded), 2 bad input (one line on stderr).  hybridpm COMMAND --help shows the
options and an example of each command.

examples:
  hybridpm ik --inner-radius 1000 --outer-radius 1500 --pose 0 0 2000 0 0 10
  hybridpm workspace --inner-radius 1000 --outer-radius 1500 --json
  hybridpm serve --port 8080"""


def package_version() -> str:
    """The installed hybridpm version (package metadata), or "unknown" when the package
    runs from a source tree without being installed."""
    try:
        return version("hybridpm")
    except PackageNotFoundError:
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command."""
    parser = Parser(
        prog="hybridpm",
        description="Kinematics, workspace, dynamics, design and simulation of the hybrid\n"
        "6-DOF parallel manipulator, one sub-command per job.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"hybridpm {package_version()}")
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
        return _fail(exc)
    except OSError as exc:
        # A file the command was asked to read or write (one line, never a traceback).
        name = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{name}{exc.strerror or exc}")
    except MemoryError:
        return _fail("out of memory: ask for fewer samples, a coarser grid or a smaller run")


def _fail(message) -> int:
    print(f"hybridpm: error: {message}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
