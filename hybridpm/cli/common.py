"""What every sub-command shares: the usage error, the design options, output helpers."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from ..model.design import Design
from ..model.units import pose_from_display, pose_to_display


class UsageError(Exception):
    """Bad command-line input: reported in one line with exit code 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (a :class:`UsageError`), no usage dump."""

    def error(self, message: str):
        raise UsageError(message)


def add_design_arguments(parser: argparse.ArgumentParser, stroke_required: bool = False) -> None:
    """The construction options shared by the sub-commands."""
    parser.add_argument("--inner-radius", type=float, required=True, metavar="RA")
    parser.add_argument("--outer-radius", type=float, required=True, metavar="RB")
    parser.add_argument("--stroke", type=float, required=stroke_required, default=None, metavar="S")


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
    kwargs = {"inner_radius": args.inner_radius, "outer_radius": args.outer_radius}
    if args.stroke is not None:
        kwargs["stroke"] = args.stroke
    return Design(**kwargs)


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


def pose_from_degrees(values) -> np.ndarray:
    """A pose (radians) from command-line values with the angles in degrees."""
    pose = np.array(values, dtype=float)
    if not np.all(np.isfinite(pose)):
        raise UsageError("pose values must be finite")
    return pose_from_display(pose)


def pose_to_degrees(pose) -> list[float]:
    """A pose as a list with the angles in degrees (for output)."""
    return [float(v) for v in pose_to_display(pose)]
