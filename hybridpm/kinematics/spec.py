"""Trajectory SPEC strings: the motions of the ``dynamics`` command and of design tasks.

A SPEC names a motion in one line (lengths in the design unit, angles in degrees, times in
seconds), in one of the forms of :data:`SPEC_SYNTAX`; every motion but quintic and file is
about a home pose.  Bad specs raise ``ValueError`` naming the spec and what is wrong.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..io.ikd import IKDData, read_ikd
from . import trajectory as tr

#: The forms of a SPEC, one per line (for help texts).
SPEC_SYNTAX = """\
  rest:T                         at rest for T s
  quintic:X,Y,Z,R,P,W:T          rest to rest from the home pose to pose X..W in T s
  quintic:X,Y,Z,R,P,W:X,Y,Z,R,P,W:T
                                 rest to rest between two poses
  circle:RADIUS:PERIOD[:TURNS]   horizontal circle of the platform origin, TURNS (default 1)
  sine:COORD:AMPL:FREQ:T         COORD (x y z roll pitch yaw) + AMPL sin(2 pi FREQ t), T s
  file:PATH                      a recorded .ikd file (time and pose columns)"""
#: Samples of a generated motion when none are asked for.
DEFAULT_SAMPLES = 501
#: The kinds of motion and how many ':'-separated fields each takes.
_FIELDS = {"rest": (1,), "quintic": (2, 3), "circle": (2, 3), "sine": (4,)}


def parse_spec(
    spec: str,
    home,
    samples: int | None = None,
    *,
    name: str = "trajectory",
    to_unit: float = 1.0,
    folder: str | os.PathLike | None = None,
) -> tuple[tr.Trajectory, IKDData | None]:
    """The trajectory named by ``spec`` and, for ``file:``, the recording it came from.

    Parameters
    ----------
    spec : str
        One of the forms of :data:`SPEC_SYNTAX`.
    home : array (6,)
        The pose the generated motions start from or move about (design unit, radians).
    samples : int, optional
        Samples of a generated motion (default ``DEFAULT_SAMPLES``); for a recording,
        resample on this many evenly spaced times (default: the recorded ones).
    name : str
        What the spec is called in error messages (``--trajectory`` on the command line).
    to_unit : float
        Design units per millimetre, for the millimetres of a recorded file.
    folder : path, optional
        Folder that a relative ``file:`` path is relative to (default: the current one).
    """
    if not isinstance(spec, str):
        raise ValueError(f"{name} must be a SPEC string such as 'circle:300:2', got {spec!r}")
    kind, _, rest = spec.partition(":")
    if kind == "file":
        if not rest:
            raise ValueError(f"bad {name} {spec!r}: file needs a PATH")
        path = rest if folder is None else os.path.join(folder, rest)
        return recorded(path, samples, to_unit)
    fields = rest.split(":") if rest else []
    if kind not in _FIELDS:
        raise ValueError(
            f"bad {name} {spec!r}: unknown kind {kind!r}; use rest, quintic, circle, sine or file"
        )
    if len(fields) not in _FIELDS[kind]:
        counts = " or ".join(str(c) for c in _FIELDS[kind])
        raise ValueError(
            f"bad {name} {spec!r}: {kind} takes {counts} ':'-separated fields, got {len(fields)}"
        )
    n = DEFAULT_SAMPLES if samples is None else samples
    try:
        return _generated(kind, fields, np.asarray(home, dtype=float), n), None
    except ValueError as exc:
        raise ValueError(f"bad {name} {spec!r}: {exc}") from None


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{what} must be finite")
    return value


def _pose(text: str) -> np.ndarray:
    parts = text.split(",")
    if len(parts) != 6:
        raise ValueError(
            f"a pose needs 6 comma-separated numbers X,Y,Z,ROLL,PITCH,YAW, got {text!r}"
        )
    pose = np.array([_number(v, "a pose value") for v in parts])
    pose[3:] = np.radians(pose[3:])
    return pose


def _generated(kind: str, fields: list[str], home: np.ndarray, n: int) -> tr.Trajectory:
    if kind == "rest":
        return tr.hold(home, _number(fields[0], "T"), n)
    if kind == "quintic":
        poses = [_pose(f) for f in fields[:-1]]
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


def recorded(
    source, samples: int | None = None, to_unit: float = 1.0
) -> tuple[tr.Trajectory, IKDData]:
    """A trajectory through the poses of an ``.ikd`` file (a path or its bytes).

    ``to_unit`` converts the file's millimetres to the design unit.  Raises ``ValueError``
    naming the file: "cannot read PATH: ..." or "PATH: line N: reason".
    """
    label = "the recording" if isinstance(source, bytes) else str(source)
    try:
        record = read_ikd(source)
    except OSError as exc:
        raise ValueError(f"cannot read {label}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    poses = record.poses
    poses[:, :3] *= to_unit
    try:
        return tr.from_samples(record.times, poses, samples), record
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
