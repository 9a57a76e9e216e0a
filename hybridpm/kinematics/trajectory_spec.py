"""Trajectories named by a short text, the ``SPEC`` of the command line and the app.

A spec is ``KIND:FIELD:...`` with lengths in the design unit, angles in degrees and times
in seconds; every motion but ``quintic`` and ``file`` is about the reset pose:

- ``rest:T``: at rest for T s;
- ``quintic:X,Y,Z,R,P,W:T``: rest to rest from the reset pose to that pose in T s, or
  ``quintic:X,Y,Z,R,P,W:X,Y,Z,R,P,W:T`` between two poses;
- ``circle:RADIUS:PERIOD[:TURNS]``: horizontal circle of the platform origin;
- ``sine:COORD:AMPL:FREQ:T``: COORD (x y z roll pitch yaw) + AMPL sin(2 pi FREQ t);
- ``file:PATH``: a recorded ``.ikd`` file (time and pose columns, in millimetres; a
  recording in a tool frame is converted to platform poses);
- ``csv:PATH``: a trajectory CSV (:mod:`hybridpm.io.trajectorycsv`: a header
  ``time_s,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg`` in any order, units in the names).
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..io.ikd import read_ikd
from ..io.trajectorycsv import read_trajectory_csv
from ..model.design import Design
from ..model.units import length_scale
from . import trajectory as tr

#: Samples of a generated motion unless told otherwise.
DEFAULT_SAMPLES = 501
_FIELDS = {"rest": (1,), "quintic": (2, 3), "circle": (2, 3), "sine": (4,)}


def parse_spec(
    spec: str,
    design: Design | None,
    samples: int | None = None,
    length_unit="mm",
    *,
    home=None,
    folder: str | os.PathLike | None = None,
) -> tuple[tr.Trajectory, list[str]]:
    """The trajectory named by ``spec`` and warnings about it.

    Parameters
    ----------
    spec : str
        See the module docstring; lengths in ``length_unit``, like the design.
    design : Design or None
        Its reset pose is the home pose, and a recording made with other radii is warned
        about; None when ``home`` is given (a task whose design is yet to be chosen).
    samples : int, optional
        Evenly spaced samples (default ``DEFAULT_SAMPLES``; for a file, its recorded times).
    home : array (6,), optional
        The pose the generated motions start from or move about (design unit, radians).
    folder : path, optional
        Folder that a relative ``file:`` or ``csv:`` path is relative to.

    Returns
    -------
    (Trajectory, list of str)

    Raises
    ------
    ValueError
        Naming the spec and what is wrong with it, or the file that cannot be read.
    """
    if not isinstance(spec, str):
        raise ValueError(f"a trajectory spec must be text, got {type(spec).__name__}")
    kind, _, rest = spec.partition(":")
    if kind in ("file", "csv"):
        if not rest:
            raise ValueError(f"bad trajectory {spec!r}: {kind} needs a PATH")
        path = rest if folder is None else os.path.join(folder, rest)
        if kind == "csv":
            return _csv(path, samples, length_unit), []
        return _recorded(path, design, samples, length_unit)
    fields = rest.split(":") if rest else []
    if kind not in _FIELDS:
        raise ValueError(
            f"bad trajectory {spec!r}: unknown kind {kind!r}; use rest, quintic, circle, sine,"
            " file or csv"
        )
    if len(fields) not in _FIELDS[kind]:
        counts = " or ".join(str(c) for c in _FIELDS[kind])
        raise ValueError(
            f"bad trajectory {spec!r}: {kind} takes {counts} ':'-separated fields, got {len(fields)}"
        )
    n = DEFAULT_SAMPLES if samples is None else samples
    start = design.reset_pose if home is None else np.asarray(home, dtype=float)
    try:
        return _generated(kind, fields, start, n), []
    except ValueError as exc:
        raise ValueError(f"bad trajectory {spec!r}: {exc}") from None


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite")
    return value


def _spec_pose(text: str) -> np.ndarray:
    parts = text.split(",")
    if len(parts) != 6:
        raise ValueError(
            f"a pose needs 6 comma-separated numbers X,Y,Z,ROLL,PITCH,YAW, got {text!r}"
        )
    pose = np.array([_number(v, "a pose value") for v in parts])
    pose[3:] = np.radians(pose[3:])
    return pose


def _generated(kind: str, fields: list[str], home: np.ndarray, n: int):
    if kind == "rest":
        return tr.hold(home, _number(fields[0], "T"), n)
    if kind == "quintic":
        poses = [_spec_pose(f) for f in fields[:-1]]
        start, goal = (home, poses[0]) if len(poses) == 1 else poses
        return tr.quintic(start, goal, _number(fields[-1], "T"), n)
    if kind == "circle":
        turns = _number(fields[2], "TURNS") if len(fields) == 3 else 1.0
        radius, period = _number(fields[0], "RADIUS"), _number(fields[1], "PERIOD")
        return tr.circle(home, radius, period, n, turns)
    amplitude = _number(fields[1], "AMPL")
    if fields[0] in tr.COORDINATES[3:]:
        amplitude = math.radians(amplitude)
    frequency, duration = _number(fields[2], "FREQ"), _number(fields[3], "T")
    return tr.sine(home, fields[0], amplitude, frequency, duration, n)


def _recorded(path: str, design: Design, samples: int | None, length_unit):
    """A trajectory through the poses of an ``.ikd`` file (which holds millimetres)."""
    try:
        record = read_ikd(path)
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    to_unit = length_scale("mm") / length_scale(length_unit)
    poses = record.platform_poses
    poses[:, :3] *= to_unit
    notes = []
    recorded = np.array([record.inner_radius, record.outer_radius, record.stroke]) * to_unit
    given = (
        recorded if design is None else [design.inner_radius, design.outer_radius, design.stroke]
    )
    if not np.allclose(given, recorded, rtol=1e-9):
        notes.append(
            f"warning: {path} was recorded with radii {record.inner_radius:g}, "
            f"{record.outer_radius:g} mm and stroke {record.stroke:g} mm, not the ones given"
        )
    try:
        return tr.from_samples(record.times, poses, samples), notes
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _csv(path: str, samples: int | None, length_unit) -> tr.Trajectory:
    """A trajectory through the poses of a trajectory CSV."""
    try:
        times, poses = read_trajectory_csv(path, length_unit)
        return tr.from_samples(times, poses, samples)
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ValueError(str(exc) if path in str(exc) else f"{path}: {exc}") from None
