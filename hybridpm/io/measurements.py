"""Calibration measurements as CSV: measured platform poses and the readings at each.

The file has the header line ``x,y,z,roll,pitch,yaw,motor1,motor2,motor3,piston1,piston2,piston3``
and one measurement per row: the platform pose measured (a laser tracker or a camera:
x, y, z in mm, roll, pitch, yaw in degrees, R = Rz(yaw) Ry(pitch) Rx(roll)) and the six
actuator readings at that pose (motors in degrees, pistons in mm).  Blank lines and lines
starting with ``#`` are skipped.  A malformed file is a ``ValueError`` naming the line and
the column.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..model.units import (
    actuators_from_display,
    actuators_to_display,
    pose_from_display,
    pose_to_display,
)
from .textfile import read_parsed, write_text

COLUMNS = tuple("x,y,z,roll,pitch,yaw,motor1,motor2,motor3,piston1,piston2,piston3".split(","))
HEADER = ",".join(COLUMNS)


def parse_measurements(text: str) -> tuple[np.ndarray, np.ndarray]:
    """Poses (M, 6) and readings (M, 6), radians and mm, of the text of a measurement file."""
    rows: list[list[float]] = []
    header_seen = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        if not header_seen:
            if tuple(cells) != COLUMNS:
                raise ValueError(
                    f"line {number}: the header must be {HEADER!r}, found {line[:80]!r}"
                )
            header_seen = True
            continue
        if len(cells) != len(COLUMNS):
            raise ValueError(f"line {number}: expected {len(COLUMNS)} values, found {len(cells)}")
        values = []
        for name, cell in zip(COLUMNS, cells, strict=True):
            try:
                value = float(cell)
            except ValueError:
                raise ValueError(f"line {number}: {name} is not a number: {cell!r}") from None
            if not math.isfinite(value):
                raise ValueError(f"line {number}: {name} is not finite: {cell!r}")
            values.append(value)
        rows.append(values)
    if not header_seen:
        raise ValueError(f"no header line {HEADER!r}: the file is empty")
    if not rows:
        raise ValueError("no measurements after the header")
    table = np.array(rows)
    return pose_from_display(table[:, :6]), actuators_from_display(table[:, 6:])


def read_measurements(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray]:
    """Read a measurement file; ``ValueError`` starting with the path for a bad one."""
    return read_parsed(path, parse_measurements)


def format_measurements(poses, readings) -> str:
    """The text of a measurement file for poses and readings (M, 6) in radians and mm."""
    table = np.concatenate([pose_to_display(poses), actuators_to_display(readings)], axis=1)
    return "\n".join([HEADER] + [",".join(map(repr, row)) for row in table.tolist()]) + "\n"


def write_measurements(path: str | os.PathLike, poses, readings) -> None:
    """Write a measurement file (see :func:`format_measurements`)."""
    write_text(path, format_measurements(poses, readings))
