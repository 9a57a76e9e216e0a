"""The ``.ikd`` file format (inverse kinematic data), written by the app and read back.

An ``.ikd`` file is text that a person can read and ``numpy.loadtxt`` can load::

    # hybridpm ikd 1
    # inner_radius: 1000 mm
    # outer_radius: 1500 mm
    # max_stroke: 2000 mm
    # units: time s, x y z mm, roll pitch yaw deg, motors deg, pistons mm
    # time x y z roll pitch yaw motor1 motor2 motor3 piston1 piston2 piston3
    0.0 0.0 0.0 2000.0 0.0 0.0 0.0 90.0 90.0 90.0 2000.0 2000.0 2000.0

The first line names the format and its version; the next three give the construction
parameters, then the units and the column names.  Every sample line holds 13 numbers
separated by spaces (or tabs), written in the shortest form that reads back to the same
float, so a file round-trips exactly.  Times never decrease.

The text is UTF-8 (a byte-order mark at the start is allowed) with lines ending in
``\n`` or ``\r\n``.  A number, in the sample lines and in the construction parameters, is
a plain decimal or exponent float as Python's ``float()`` reads ASCII text: an optional
sign, digits with an optional decimal point (or a point and digits), an optional exponent
``e`` or ``E`` with an optional sign and digits (``2000``, ``-0.5``, ``.25``, ``1e-3``,
``2.5E+06``), and nothing else: no underscores (``2_000``), no digits other than ASCII
0-9, no ``nan`` or ``inf`` (values must be finite).  The construction parameters go
through the validation of :class:`hybridpm.model.design.Design` (its documented length
ranges).  A malformed file raises :class:`IKDError` with the line number.

Two optional header lines carry more, as one-line JSON (readers that do not know them take
them for comments):

- ``# design: {...}`` the full design as a design file (:mod:`hybridpm.io.designfile`:
  limits, platform radii, the built machine's leg geometry), written only for a design that
  is not the thesis design of its radii, whose radii and stroke it repeats;
- ``# tool: {"tcp": [...], "orientation": [...], "pivot": [...]}`` the tool frame
  (:mod:`hybridpm.model.toolframe`; mm and radians): the x .. yaw columns then hold the
  *commands* in that tool frame, not platform poses (see :attr:`IKDData.platform_poses`).
"""

from __future__ import annotations

import io
import json
import math
import os
import re
from dataclasses import dataclass

import numpy as np

from ..model.design import Design
from ..model.toolframe import ToolFrame, platform_from_commands
from ..model.units import (
    actuators_from_display,
    actuators_to_display,
    pose_from_display,
    pose_to_display,
)
from .designfile import design_from_dict, design_to_dict
from .textfile import read_capped

MAGIC = "# hybridpm ikd"
VERSION = 1
COLUMNS = "time x y z roll pitch yaw motor1 motor2 motor3 piston1 piston2 piston3".split()
UNITS = "time s, x y z mm, roll pitch yaw deg, motors deg, pistons mm"
_PARAMETERS = ("inner_radius", "outer_radius", "max_stroke")
#: One number of the documented syntax (see the module docstring).
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: A character that cannot be part of a sample body of that syntax.
_NOT_IN_BODY = re.compile(r"[^0-9eE+\-. \t\n]")
_FIELD_SEPARATOR = re.compile(r"[ \t]+")


class IKDError(ValueError):
    """A malformed ``.ikd`` file: ``line`` (1-based) and ``reason``."""

    def __init__(self, line: int, reason: str):
        super().__init__(f"line {line}: {reason}")
        self.line = line
        self.reason = reason


@dataclass(frozen=True)
class IKDData:
    """The contents of an ``.ikd`` file.

    Attributes
    ----------
    inner_radius, outer_radius, stroke : float
        Construction parameters (mm).
    samples : array (M, 13)
        time (s), x, y, z (mm), roll, pitch, yaw (deg), motors 1-3 (deg), pistons 1-3 (mm).
    full_design : Design or None
        The design of the ``# design:`` line (None in a file without one).
    tool : ToolFrame or None
        The tool frame of the ``# tool:`` line; the pose columns then hold commands.
    """

    inner_radius: float
    outer_radius: float
    stroke: float
    samples: np.ndarray
    full_design: Design | None = None
    tool: ToolFrame | None = None

    @property
    def times(self) -> np.ndarray:
        """Sample times (s), shape (M,)."""
        return self.samples[:, 0]

    @property
    def poses(self) -> np.ndarray:
        """The pose columns in radians (x, y, z mm; roll, pitch, yaw rad), shape (M, 6):
        platform poses, or commands in the tool frame of :attr:`tool`."""
        return pose_from_display(self.samples[:, 1:7])

    @property
    def platform_poses(self) -> np.ndarray:
        """Platform poses (M, 6) in radians and mm, converted from the tool frame if any."""
        if self.tool is None:
            return self.poses
        return platform_from_commands(self.tool, self.poses).reshape(-1, 6)

    @property
    def actuators(self) -> np.ndarray:
        """Actuator vectors in radians and mm, shape (M, 6)."""
        return actuators_from_display(self.samples[:, 7:13])

    def design(self) -> Design:
        """The recorded Design: the full one of the ``# design:`` line if there is one,
        else the thesis design of the recorded radii and stroke."""
        if self.full_design is not None:
            return self.full_design
        return Design(self.inner_radius, self.outer_radius, self.stroke)


def sample_rows(times, poses, actuators) -> np.ndarray:
    """Sample rows (M, 13) in file units from times (M,), poses (M, 6) and actuators (M, 6)
    in radians and mm."""
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    rows = np.empty((poses.shape[0], 13))
    rows[:, 0] = times
    rows[:, 1:7] = pose_to_display(poses)
    rows[:, 7:13] = actuators_to_display(np.atleast_2d(np.asarray(actuators, dtype=float)))
    return rows


def format_ikd(design: Design, samples, tool: ToolFrame | None = None) -> str:
    """The text of an ``.ikd`` file for ``design`` and sample rows (M, 13) in file units.

    A design other than the thesis design of its radii adds the ``# design:`` line; a
    ``tool`` adds the ``# tool:`` line (the rows' pose columns are then its commands).
    """
    samples = np.asarray(samples, dtype=float).reshape(-1, 13)
    if not np.all(np.isfinite(samples)):
        raise ValueError("samples must be finite")
    header = [
        f"{MAGIC} {VERSION}",
        f"# inner_radius: {design.inner_radius!r} mm",
        f"# outer_radius: {design.outer_radius!r} mm",
        f"# max_stroke: {design.stroke!r} mm",
    ]
    if design != Design(design.inner_radius, design.outer_radius, design.stroke):
        header.append("# design: " + json.dumps(design_to_dict(design), separators=(",", ":")))
    if tool is not None:
        header.append("# tool: " + json.dumps(tool.as_dict(), separators=(",", ":")))
    header += [
        f"# units: {UNITS}",
        "# " + " ".join(COLUMNS),
    ]
    # repr gives the shortest decimal that reads back to the same float.
    body = [" ".join(map(repr, row)) for row in samples.tolist()]
    return "\n".join(header + body) + "\n"


def write_ikd(
    path: str | os.PathLike, design: Design, samples, tool: ToolFrame | None = None
) -> None:
    """Write an ``.ikd`` file (see :func:`format_ikd`)."""
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write(format_ikd(design, samples, tool))


def read_ikd(source) -> IKDData:
    """Read an ``.ikd`` file from a path, bytes, or an open text file.

    Raises :class:`IKDError` with the line number and the reason for a malformed file,
    ``OSError`` for a path that cannot be read and ``ValueError`` for one that is not a
    regular file or larger than :data:`hybridpm.io.textfile.MAX_FILE_BYTES`.
    """
    if isinstance(source, bytes):
        try:
            text = source.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = source[: exc.start].count(b"\n") + 1
            raise IKDError(line, "not UTF-8 text") from None
        return parse_ikd(text)
    if isinstance(source, (str, os.PathLike)):
        return read_ikd(read_capped(source))
    if isinstance(source, io.TextIOBase):
        return parse_ikd(source.read())
    raise TypeError(f"cannot read an .ikd file from {type(source).__name__}")


def parse_ikd(text: str) -> IKDData:
    """Parse the text of an ``.ikd`` file (see :func:`read_ikd`)."""
    # Lines end at "\n" only (a "\r" before it is dropped), so line numbers are an editor's.
    text = text.removeprefix("\ufeff").replace("\r\n", "\n")
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()
    if not lines:
        raise IKDError(1, "the file is empty")
    first = lines[0].strip()
    if not first.startswith(MAGIC):
        raise IKDError(1, f"expected the header {MAGIC!r} {VERSION}, found {first[:40]!r}")
    version = first[len(MAGIC) :].strip()
    if version != str(VERSION):
        raise IKDError(1, f"unsupported format version {version!r} (this reader knows {VERSION})")
    params: dict = {}
    body = len(lines)
    columns_seen = False
    for index in range(1, len(lines)):
        line = lines[index].strip()
        if not line:
            continue
        if not line.startswith("#"):
            body = index
            break
        columns_seen |= _header_line(index + 1, line[1:].strip(), params)
    if not columns_seen:
        raise IKDError(min(body + 1, len(lines)), "missing the column-name line before the samples")
    missing = [p for p in _PARAMETERS if p not in params]
    if missing:
        raise IKDError(body, f"missing header field {missing[0]!r}")
    try:
        Design(params["inner_radius"], params["outer_radius"], params["max_stroke"])
    except ValueError as exc:
        raise IKDError(2, f"invalid construction parameters: {exc}") from None
    radii = (params["inner_radius"], params["outer_radius"], params["max_stroke"])
    full = params.get("design")
    if full is not None:
        number, full = full
        if (full.inner_radius, full.outer_radius, full.stroke) != radii:
            raise IKDError(number, "the design line's radii and stroke differ from the header's")
    tool = params.get("tool")
    samples = _samples(lines, body)
    return IKDData(*radii, samples, full, None if tool is None else tool[1])


def _samples(lines: list[str], body: int) -> np.ndarray:
    """Sample rows from ``lines[body:]``: numpy's parser for a body of the documented
    characters, else (or if numpy refuses it) line by line, which names the bad line."""
    text = "\n".join(lines[body:])
    if not text.strip():
        return np.empty((0, 13))
    if _NOT_IN_BODY.search(text) is None:
        try:
            # Within these characters numpy reads exactly the documented number syntax.
            samples = np.loadtxt(io.StringIO(text), comments=None, ndmin=2)
        except ValueError:
            pass
        else:
            if (
                samples.shape[1] == 13
                and np.all(np.isfinite(samples))
                and np.all(np.diff(samples[:, 0]) >= 0)
            ):
                return samples
    rows: list[list[float]] = []
    for number in range(body + 1, len(lines) + 1):
        line = lines[number - 1].strip(" \t")
        if not line:
            continue
        if line.startswith("#"):
            raise IKDError(number, "header line after the samples")
        rows.append(_sample_line(number, line, rows[-1][0] if rows else None))
    return np.array(rows, dtype=float).reshape(-1, 13)


def parse_number(text: str) -> float:
    """A number of the documented syntax (see the module docstring) as a float.

    Raises
    ------
    ValueError
        For any other text, or a value too large to be finite (``1e999``).
    """
    if _NUMBER.fullmatch(text) is None:
        spelled = text.lstrip("+-").lower() in ("nan", "inf", "infinity")
        raise ValueError(f"{'not finite' if spelled else 'not a number'}: {text!r}")
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"not finite: {text!r}")
    return value


def _header_line(number: int, content: str, params: dict) -> bool:
    """Take one header line; True if it is the column-name line."""
    if content.split() == COLUMNS:
        return True
    key, sep, value = content.partition(":")
    key = key.strip()
    if not sep:
        if len(content.split()) == len(COLUMNS):
            raise IKDError(number, "column names must be: " + " ".join(COLUMNS))
        return False  # a free comment
    if key in _PARAMETERS:
        parts = value.split()
        if len(parts) != 2 or parts[1] != "mm":
            raise IKDError(number, f"{key} must be a number followed by 'mm'")
        try:
            params[key] = parse_number(parts[0])
        except ValueError as exc:
            raise IKDError(number, f"{key} is {exc}") from None
    elif key in _JSON_LINES:
        try:
            params[key] = (number, _JSON_LINES[key](json.loads(value)))
        except ValueError as exc:
            raise IKDError(number, f"bad {key} line: {exc}") from None
    return False


#: Optional JSON header lines and what reads them.
_JSON_LINES = {"design": design_from_dict, "tool": ToolFrame.from_dict}


def _sample_line(number: int, line: str, previous_time: float | None) -> list[float]:
    fields = _FIELD_SEPARATOR.split(line)
    if len(fields) != len(COLUMNS):
        raise IKDError(number, f"expected {len(COLUMNS)} numbers, found {len(fields)}")
    values = []
    for name, field in zip(COLUMNS, fields, strict=True):
        try:
            values.append(parse_number(field))
        except ValueError as exc:
            raise IKDError(number, f"{name} is {exc}") from None
    if previous_time is not None and values[0] < previous_time:
        raise IKDError(
            number, f"time {values[0]!r} is before the previous sample's {previous_time!r}"
        )
    return values
