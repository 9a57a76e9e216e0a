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
import itertools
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
from .textfile import BLOCK_SIZE, TextDecodeError, chunks_of, file_chunks, line_blocks

MAGIC = "# hybridpm ikd"
VERSION = 1
COLUMNS = "time x y z roll pitch yaw motor1 motor2 motor3 piston1 piston2 piston3".split()
UNITS = "time s, x y z mm, roll pitch yaw deg, motors deg, pistons mm"
_PARAMETERS = ("inner_radius", "outer_radius", "max_stroke")
#: One number of the documented syntax (see the module docstring).
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: The characters a sample body of that syntax is made of.
_BODY_CHARS = b"0123456789eE+-. \t\n"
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

    The text is parsed a block of lines at a time (:func:`hybridpm.io.textfile.line_blocks`),
    so the memory needed is about the samples' array plus a block, whatever the file's size.

    Raises :class:`IKDError` with the line number and the reason for a malformed file,
    ``OSError`` for a path that cannot be read and ``ValueError`` for one that is not a
    regular file or larger than :data:`hybridpm.io.textfile.MAX_FILE_BYTES`.
    """
    if isinstance(source, (bytes, bytearray)):
        chunks = chunks_of(source)
    elif isinstance(source, (str, os.PathLike)):
        chunks = file_chunks(source)
    elif isinstance(source, io.TextIOBase):
        chunks = iter(lambda: source.read(BLOCK_SIZE), "")
    else:
        raise TypeError(f"cannot read an .ikd file from {type(source).__name__}")
    return _parse_blocks(chunks)


def parse_ikd(text: str) -> IKDData:
    """Parse the text of an ``.ikd`` file (see :func:`read_ikd`)."""
    return _parse_blocks(chunks_of(text))


def _parse_blocks(chunks) -> IKDData:
    """The file of text ``chunks`` (bytes or str): header line by line, samples a block of
    lines at a time."""
    blocks = line_blocks(chunks)
    try:
        params, first, rest = _header(blocks)
        samples = _samples(first, rest, blocks)
    except TextDecodeError as exc:
        raise IKDError(exc.line, "not UTF-8 text") from None
    finally:
        blocks.close()  # closes a file being read
    radii = (params["inner_radius"], params["outer_radius"], params["max_stroke"])
    # The JSON lines are kept as (line number, value).
    full = params.get("design", (0, None))[1]
    tool = params.get("tool", (0, None))[1]
    return IKDData(*radii, samples, full, tool)


def _lines(text: str) -> list[str]:
    """The lines of a block (its final line end ends a line, it does not start one)."""
    lines = text.split("\n")
    if lines[-1] == "":
        lines.pop()
    return lines


def _header(blocks) -> tuple[dict, int, str]:
    """The header fields (see :func:`_header_line`), the number of the first sample line
    and the text from it to the end of its block (empty without samples)."""
    params: dict = {}
    columns_seen = False
    number = 0
    for first, text in blocks:
        lines = _lines(text)
        for index, raw in enumerate(lines):
            number = first + index
            line = raw.strip()
            if number == 1:
                _magic_line(line)
            elif line.startswith("#"):
                columns_seen |= _header_line(number, line[1:].strip(), params)
            elif line:
                _check_header(params, columns_seen, number, number - 1)
                return params, number, "\n".join(lines[index:])
    if number == 0:
        raise IKDError(1, "the file is empty")
    _check_header(params, columns_seen, number, number)
    return params, number + 1, ""


def _magic_line(line: str) -> None:
    if not line.startswith(MAGIC):
        raise IKDError(1, f"expected the header {MAGIC!r} {VERSION}, found {line[:40]!r}")
    version = line[len(MAGIC) :].strip()
    if version != str(VERSION):
        raise IKDError(1, f"unsupported format version {version!r} (this reader knows {VERSION})")


def _check_header(params: dict, columns_seen: bool, body: int, last: int) -> None:
    """Refuse an incomplete header: ``body`` is the line where the samples start (or the
    last line), ``last`` the header's last line."""
    if not columns_seen:
        raise IKDError(body, "missing the column-name line before the samples")
    missing = [p for p in _PARAMETERS if p not in params]
    if missing:
        raise IKDError(last, f"missing header field {missing[0]!r}")
    try:
        Design(params["inner_radius"], params["outer_radius"], params["max_stroke"])
    except ValueError as exc:
        raise IKDError(2, f"invalid construction parameters: {exc}") from None
    radii = (params["inner_radius"], params["outer_radius"], params["max_stroke"])
    if "design" in params:
        number, full = params["design"]
        if (full.inner_radius, full.outer_radius, full.stroke) != radii:
            raise IKDError(number, "the design line's radii and stroke differ from the header's")


def _samples(first: int, text: str, blocks) -> np.ndarray:
    """Sample rows (M, 13) of the block ``text`` starting at line ``first`` and of the
    remaining ``blocks``."""
    parts = []
    previous = None
    for number, block in itertools.chain([(first, text)], blocks):
        rows = _sample_block(number, block, previous)
        if len(rows):
            parts.append(rows)
            previous = rows[-1, 0]
    if not parts:
        return np.empty((0, 13))
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _sample_block(first: int, text: str, previous: float | None) -> np.ndarray:
    """Sample rows (k, 13) of the lines ``text`` starting at line ``first``, the samples
    after one at time ``previous``: numpy's parser for a block of the documented
    characters, else (or if numpy refuses it) line by line, which names the bad line."""
    if not text.strip(" \t\n"):
        return np.empty((0, 13))
    if text.isascii() and not text.encode("ascii").translate(None, _BODY_CHARS):
        try:
            # Within these characters numpy reads exactly the documented number syntax.
            samples = np.loadtxt(io.StringIO(text), comments=None, ndmin=2)
        except ValueError:
            pass
        else:
            times = samples[:, 0]
            if (
                samples.shape[1] == 13
                and np.all(np.isfinite(samples))
                and np.all(np.diff(times) >= 0)
                and (previous is None or times[0] >= previous)
            ):
                return samples
    rows: list[list[float]] = []
    for number, line in enumerate(_lines(text), start=first):
        line = line.strip(" \t")
        if not line:
            continue
        if line.startswith("#"):
            raise IKDError(number, "header line after the samples")
        rows.append(_sample_line(number, line, rows[-1][0] if rows else previous))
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
