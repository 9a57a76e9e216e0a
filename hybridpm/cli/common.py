"""What every sub-command shares: the usage error, the design options, output helpers."""

from __future__ import annotations

import argparse
import json
import math
import re

import numpy as np

from ..dynamics.massprops import STANDARD_GRAVITY, MassProperties
from ..io.designfile import read_design
from ..io.ikd import read_ikd
from ..model.design import LENGTH_RANGE, MAX_LENGTH_RATIO, Design
from ..model.toolframe import ToolFrame
from ..model.units import length_scale, pose_from_display, pose_to_display


class UsageError(Exception):
    """Bad command-line input: reported in one line with exit code 2."""


#: What argparse takes for a negative number rather than an option: its own integers and
#: decimals, and exponent forms (-1e3, -2.5E-4) and -inf / -nan too, which it would take
#: for unknown options.
NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity|nan)$", re.I)


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (a :class:`UsageError`), no usage dump,
    and which reads every negative number (``--pose -1e3 0 2000 0 0 0``) as a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse's matcher knows no exponents; no option of ours looks like a number.
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str):
        raise UsageError(message)


def add_design_arguments(parser: argparse.ArgumentParser, stroke_required: bool = False) -> None:
    """The construction options shared by the sub-commands: the radii and the stroke, or
    ``--design FILE`` (a design file, or an ``.ikd`` recording whose header gives one)."""
    low, high = LENGTH_RANGE
    group = parser.add_argument_group(
        f"design (the radii, or --design; every length from {low:g} to {high:g}, the largest "
        f"at most {MAX_LENGTH_RATIO:g} times the smallest)"
    )
    group.add_argument(
        "--inner-radius", type=float, default=None, metavar="RA", help="base radius of motor legs"
    )
    group.add_argument(
        "--outer-radius",
        type=float,
        default=None,
        metavar="RB",
        help="base radius of piston legs (> RA)",
    )
    group.add_argument(
        "--stroke",
        type=float,
        default=None,
        metavar="S",
        help="piston stroke"
        + (" (required with the radii)" if stroke_required else " (default 2000)"),
    )
    group.add_argument(
        "--design",
        default=None,
        metavar="FILE",
        help="design file (.json: radii, limits, built geometry) or .ikd recording, in "
        "place of --inner-radius, --outer-radius and --stroke",
    )
    parser.set_defaults(_stroke_required=stroke_required)


def add_engine_arguments(parser: argparse.ArgumentParser, workers: int | None = None) -> None:
    """Where the work runs (:class:`hybridpm.engine.Engine`): local workers or a cluster;
    ``workers`` is the default of ``--workers`` (None: one per core)."""
    where = parser.add_mutually_exclusive_group()
    default = "one per core" if workers is None else f"{workers}"
    where.add_argument(
        "--workers",
        type=int,
        default=workers,
        metavar="N",
        help=f"worker processes of a local dask cluster (default: {default}; 1: serial)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on an existing dask cluster, e.g. tcp://10.0.0.5:8786",
    )


def add_length_unit_argument(parser: argparse.ArgumentParser) -> None:
    """``--length-unit`` (mm, cm or m): the unit of the design lengths, mm by default."""
    parser.add_argument(
        "--length-unit",
        default="mm",
        choices=("mm", "cm", "m"),
        help="unit of the design lengths (default mm)",
    )


def add_payload_offset_argument(parser: argparse.ArgumentParser) -> None:
    """``--payload-offset X Y Z``: the payload's position in the platform frame."""
    parser.add_argument(
        "--payload-offset",
        type=float,
        nargs=3,
        default=(0.0, 0.0, 0.0),
        metavar=("X", "Y", "Z"),
        help="payload position in the platform frame (design unit)",
    )


def design_from(args: argparse.Namespace) -> Design:
    """The Design named by the construction options (ValueError on bad values)."""
    radii = (args.inner_radius, args.outer_radius, args.stroke)
    if args.design is not None:
        if any(v is not None for v in radii):
            raise UsageError("give --design or --inner-radius/--outer-radius/--stroke, not both")
        return _design_file(args.design)
    missing = [
        f"--{n}" for n, v in (("inner-radius", radii[0]), ("outer-radius", radii[1])) if v is None
    ]
    if args.stroke is None and getattr(args, "_stroke_required", False):
        missing.append("--stroke")
    if missing:
        raise UsageError(
            f"the following arguments are required: {', '.join(missing)} (or --design FILE)"
        )
    kwargs = {"inner_radius": args.inner_radius, "outer_radius": args.outer_radius}
    if args.stroke is not None:
        kwargs["stroke"] = args.stroke
    return Design(**kwargs)


def _design_file(path: str) -> Design:
    if path.lower().endswith(".ikd"):
        try:
            return read_ikd(path).design()
        except OSError as exc:
            raise UsageError(f"cannot read {path}: {exc.strerror or exc}") from None
        except ValueError as exc:
            raise UsageError(f"{path}: {exc}") from None
    return read_design(path)


def add_tool_arguments(parser: argparse.ArgumentParser) -> None:
    """``--tool`` and ``--pivot``: poses given and shown are commands in that tool frame."""
    group = parser.add_argument_group(
        "tool frame (poses are then tool commands; see hybridpm.model.toolframe)"
    )
    group.add_argument(
        "--tool",
        type=float,
        nargs=6,
        default=None,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="tool centre point (design unit) and orientation (deg) on the platform",
    )
    group.add_argument(
        "--pivot",
        type=float,
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="pivot point of rotations in the tool frame (default: the tool centre point)",
    )


def tool_from(args: argparse.Namespace, design: Design) -> ToolFrame | None:
    """The ToolFrame of ``--tool`` / ``--pivot``, or None when neither is given; its points
    within the design's :attr:`~hybridpm.model.design.Design.max_extent`."""
    if args.tool is None and args.pivot is None:
        return None
    tool = ToolFrame.from_display(args.tool, args.pivot)
    design.check_extent("the --tool point", tool.tcp)
    design.check_extent("--pivot", tool.pivot)
    return tool


def add_mass_arguments(parser: argparse.ArgumentParser, mass_default: float | None = None) -> None:
    """The length unit and the moving masses (``--mass`` required unless it has a default)."""
    add_length_unit_argument(parser)
    parser.add_argument(
        "--mass",
        type=float,
        required=mass_default is None,
        default=mass_default,
        metavar="KG",
        help="platform mass, a uniform triangular plate through the outer anchors"
        + ("" if mass_default is None else f" (default {mass_default:g})"),
    )
    parser.add_argument(
        "--payload", type=float, default=0.0, metavar="KG", help="point payload mass"
    )
    add_payload_offset_argument(parser)
    parser.add_argument(
        "--motor-inertia",
        type=float,
        default=0.0,
        metavar="KGM2",
        help="inertia of each rotating input link about its motor axis",
    )


def massprops_from(args: argparse.Namespace, design: Design) -> MassProperties:
    """The mass properties named by :func:`add_mass_arguments` (and ``--rod-mass``,
    ``--gravity`` where a command has them), SI."""
    scale = length_scale(args.length_unit)
    return MassProperties.uniform(
        args.mass,
        design.platform_outer * scale,
        payload=args.payload,
        payload_com=np.asarray(args.payload_offset) * scale,
        motor_inertia=args.motor_inertia,
        rod_mass=getattr(args, "rod_mass", 0.0),
        gravity=getattr(args, "gravity", STANDARD_GRAVITY),
    )


def emit(payload, as_json: bool, text: str) -> None:
    """Print ``payload`` as JSON or ``text`` for people.

    The JSON is always valid: NaN and infinities (not JSON numbers) are written as null.
    """
    print(json.dumps(json_safe(payload), allow_nan=False) if as_json else text)


def json_safe(value):
    """``value`` with every non-finite float replaced by None, numpy scalars and arrays as
    Python numbers and lists (for :func:`json.dumps`)."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def fmt(values) -> str:
    """Numbers joined for a readable line."""
    return " ".join(f"{v:.6f}" for v in np.atleast_1d(values))


def pose_from_degrees(values, design: Design, name: str = "--pose") -> np.ndarray:
    """A pose (radians) from command-line values with the angles in degrees; the position
    within the design's :attr:`~hybridpm.model.design.Design.max_extent`."""
    pose = np.array(values, dtype=float)
    if not np.all(np.isfinite(pose)):
        raise UsageError(f"{name} values must be finite")
    design.check_extent(f"the position of {name}", pose[:3])
    return pose_from_display(pose)


def pose_to_degrees(pose) -> list[float]:
    """A pose as a list with the angles in degrees (for output)."""
    return [float(v) for v in pose_to_display(pose)]
