"""The hybridpm command line: one sub-command per job.

Sub-commands are registered by the ``register(subparsers)`` functions of their modules.
``COMMANDS`` names the module of each, so that a run imports only the module of the command
it runs: the modules of ``calibrate`` and ``optimize`` alone (scipy.optimize, numba, pymoo)
would otherwise add about a second to every ``hybridpm ik``.  Help and a mistyped command
load them all.  Bad input gives a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import PackageNotFoundError, version

from .common import Parser, UsageError

#: The sub-commands in the order the help lists them, each with its module in this package.
COMMANDS = {
    "ik": "kinematics",
    "fk": "kinematics",
    "serve": "serve",
    "synth": "synthesis",
    "dynamics": "dynamics",
    "workspace": "workspace",
    "design-study": "workspace",
    "calibrate": "calibration",
    "check-trajectory": "motion",
    "setpoints": "motion",
    "tolerance": "tolerance",
    "export-mjcf": "simulate",
    "simulate": "simulate",
    "optimize": "optimize",
    "compile-kernels": "optimize",
    "stiffness": "stiffness",
    "render": "render",
}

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


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of every sub-command, or of ``command``'s module alone when it is one of
    ``COMMANDS``."""
    parser = Parser(
        prog="hybridpm",
        description="Kinematics, workspace, dynamics, design and simulation of the hybrid\n"
        "6-DOF parallel manipulator, one sub-command per job.",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"hybridpm {package_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    modules = [COMMANDS[command]] if command in COMMANDS else dict.fromkeys(COMMANDS.values())
    for name in modules:
        importlib.import_module(f".{name}", __package__).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    argv = sys.argv[1:] if argv is None else argv
    # The top level has only flags, so the first word that is not one names the command.
    command = next((word for word in argv if not word.startswith("-")), None)
    try:
        args = build_parser(command).parse_args(argv)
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
