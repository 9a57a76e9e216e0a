"""Time-stamped trajectories in and actuator setpoints out, as CSV.

A **trajectory file** has a header line naming its columns with their units, then one
sample per row::

    time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg
    0.0,0.0,0.0,2000.0,0.0,0.0,0.0
    0.5,10.0,0.0,2000.0,0.0,0.0,1.5

- ``time_s`` or ``time_ms``: the sample time, never decreasing;
- ``x``, ``y``, ``z`` with ``_mm``, ``_cm`` or ``_m``; ``roll``, ``pitch``, ``yaw`` with
  ``_deg`` or ``_rad`` (R = Rz(yaw) Ry(pitch) Rx(roll)).

The seven columns may come in any order; nothing else may.  The poses are platform poses,
or commands in a tool frame when the user says so (:mod:`hybridpm.model.toolframe`).
Blank lines and lines starting with ``#`` are skipped.

A **setpoint file** (:func:`format_setpoints`) is what a drive controller reads: ``time_s``
then ``motor1_deg .. motor3_deg, piston1_mm .. piston3_mm`` (readings, offsets included),
and optionally the rates ``motor1_deg_s .. piston3_mm_s``.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..model.units import LENGTH_UNITS, actuators_to_display, length_scale
from .textfile import read_parsed

_TIME_UNITS = {"s": 1.0, "ms": 1e-3}
_ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
POSE_COLUMNS = ("x", "y", "z", "roll", "pitch", "yaw")
#: Header of a trajectory file in the units of :func:`format_trajectory_csv`.
HEADER = "time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg"
SETPOINT_COLUMNS = ("motor1", "motor2", "motor3", "piston1", "piston2", "piston3")


def _column_scales(names: list[str], number: int, length_unit: str) -> tuple[list[int], np.ndarray]:
    """The column of time, x .. yaw and the factor of each to seconds, design unit, radians."""
    to_unit = 1.0 / length_scale(length_unit)
    found: dict[str, tuple[int, float]] = {}
    for col, name in enumerate(names):
        quantity, _, unit = name.rpartition("_")
        if not quantity and name in ("time",) + POSE_COLUMNS:
            raise ValueError(
                f"line {number}: column {name!r} needs its unit, e.g. {name}_{'s' if name == 'time' else 'mm' if name in 'xyz' else 'deg'}"
            )
        if quantity == "time":
            units = _TIME_UNITS
        elif quantity in POSE_COLUMNS[:3]:
            units = {u: s * to_unit for u, s in LENGTH_UNITS.items()}
        elif quantity in POSE_COLUMNS[3:]:
            units = _ANGLE_UNITS
        else:
            raise ValueError(
                f"line {number}: unknown column {name!r}; use time_s, x_mm .. z_mm, "
                "roll_deg .. yaw_deg (units: s or ms; mm, cm or m; deg or rad)"
            )
        if unit not in units:
            raise ValueError(f"line {number}: column {name!r} has no unit of {', '.join(units)}")
        if quantity in found:
            raise ValueError(f"line {number}: column {quantity!r} given twice")
        found[quantity] = (col, units[unit])
    missing = [q for q in ("time",) + POSE_COLUMNS if q not in found]
    if missing:
        raise ValueError(
            f"line {number}: missing column {missing[0]!r} (with a unit, e.g. {missing[0]}_s)"
        )
    order = [found[q] for q in ("time",) + POSE_COLUMNS]
    return [c for c, _ in order], np.array([s for _, s in order])


def parse_trajectory_csv(text: str, length_unit: str = "mm") -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) in seconds and poses (N, 6) in ``length_unit`` and radians."""
    columns = None
    rows = []
    previous = -math.inf
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [c.strip() for c in line.split(",")]
        if columns is None:
            columns, scales = _column_scales(cells, number, length_unit)
            width = len(cells)
            continue
        if len(cells) != width:
            raise ValueError(f"line {number}: expected {width} values, found {len(cells)}")
        try:
            values = np.array([float(cells[c]) for c in columns])
        except ValueError:
            bad = next(c for c in columns if not _is_number(cells[c]))
            raise ValueError(
                f"line {number}: column {bad + 1} is not a number: {cells[bad]!r}"
            ) from None
        if not np.all(np.isfinite(values)):
            raise ValueError(f"line {number}: values must be finite")
        values *= scales
        if values[0] < previous:
            raise ValueError(
                f"line {number}: time {values[0]:g} s is before the previous sample's {previous:g} s"
            )
        previous = values[0]
        rows.append(values)
    if columns is None:
        raise ValueError(f"no header line (e.g. {HEADER!r}): the file is empty")
    if len(rows) < 2:
        raise ValueError(f"a trajectory needs at least 2 samples, found {len(rows)}")
    table = np.array(rows)
    return table[:, 0], table[:, 1:]


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def read_trajectory_csv(
    path: str | os.PathLike, length_unit: str = "mm"
) -> tuple[np.ndarray, np.ndarray]:
    """Read a trajectory file; ``ValueError`` starting with the path for a bad one."""
    return read_parsed(path, lambda text: parse_trajectory_csv(text, length_unit))


def format_trajectory_csv(times, poses) -> str:
    """A trajectory file (header :data:`HEADER`) for times (N,) and poses (N, 6) in mm, rad."""
    table = np.column_stack([times, poses])
    table[:, 4:] = np.degrees(table[:, 4:])
    return "\n".join([HEADER] + [",".join(map(repr, r)) for r in table.tolist()]) + "\n"


def format_setpoints(times, actuators, rates=None) -> str:
    """A setpoint file for times (N,), readings (N, 6) and optional rates (N, 6), radians
    and mm (per second for the rates)."""
    header = ["time_s"] + [
        f"{n}_{u}" for n, u in zip(SETPOINT_COLUMNS, ("deg",) * 3 + ("mm",) * 3, strict=True)
    ]
    parts = [np.asarray(times, dtype=float)[:, None], actuators_to_display(actuators)]
    if rates is not None:
        header += [f"{h}_s" for h in header[1:7]]
        parts.append(actuators_to_display(rates))
    table = np.concatenate(parts, axis=1)
    return "\n".join([",".join(header)] + [",".join(map(repr, r)) for r in table.tolist()]) + "\n"
