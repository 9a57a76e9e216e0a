"""Design tasks: what the manipulator must do, read from a JSON task file and checked.

A task names the poses to reach (an explicit list, a recorded ``.ikd`` file, a trajectory
SPEC and/or a workspace box sampled at orientations), the load and motion for the efforts,
the requirements (constraints), the design variables with their bounds and the objectives.
The schema, with every default, is documented in ``docs/optimize.md``; task files are in
millimetres and degrees (efforts and ratings in SI).  A malformed task raises
:class:`TaskError` (a ``ValueError``) naming the field, e.g. ``requirements.min_conditioning:
must be a number ..., got '0.05'``.

This module is over 400 lines because it is the whole schema: one parser per section, each
next to its defaults, so that the documentation and the code can be read side by side.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, replace

import numpy as np

from ..analysis.elastic import DEFAULT_MOTOR_STIFFNESS, DEFAULT_PISTON_STIFFNESS
from ..analysis.orientation import tilt_poses
from ..dynamics.massprops import MassProperties
from ..io.textfile import read_capped
from ..kinematics.trajectory import Trajectory, from_samples
from ..kinematics.trajectory_spec import parse_spec
from ..model.design import Design
from ..model.pose import box_grid
from ..model.units import length_scale, pose_from_display
from .objectives import OBJECTIVES

#: The design variables a task may optimise, in the order of a variable vector.
DESIGN_VARIABLES = (
    "inner_radius",
    "outer_radius",
    "stroke",
    "platform_inner_radius",
    "platform_outer_radius",
)
#: Values of the construction parameters that are neither variables nor fixed (mm); the
#: platform radii default to the base radii (the thesis's congruent platform).
DEFAULT_FIXED = {"inner_radius": 1000.0, "outer_radius": 1500.0, "stroke": 2000.0}
#: Caps that give a clean error instead of a MemoryError.
MAX_POSES = 100_000
MAX_GRID_POINTS = 50
MAX_ORIENTATIONS = 1000
MAX_SAMPLES = 100_000
MAX_POPULATION = 1000
MAX_GENERATIONS = 1000
#: Search defaults (the command line and the app may override them).
DEFAULT_POPULATION = 40
DEFAULT_GENERATIONS = 30
DEFAULT_SEED = 1
#: Trajectory samples when the task gives none.
DEFAULT_TRAJECTORY_SAMPLES = 201
#: Actuator errors (1 sigma) of the accuracy objectives: degrees and millimetres.
DEFAULT_MOTOR_SIGMA_DEG = 0.01
DEFAULT_PISTON_SIGMA_MM = 0.01
#: Grid resolution of the workspace-volume objective.
DEFAULT_VOLUME_RESOLUTION = 16

_TOP_LEVEL = (
    "poses",
    "recording",
    "trajectory",
    "home",
    "samples",
    "workspace",
    "load",
    "requirements",
    "variables",
    "fixed",
    "objectives",
    "accuracy",
    "stiffness",
    "workspace_volume",
    "search",
    "units",
    "name",
)


class TaskError(ValueError):
    """A malformed task: the message starts with the field at fault."""


@dataclass(frozen=True)
class Load:
    """Mass properties of the task (SI): platform plate, point payload, input links."""

    mass: float = 0.0
    payload: float = 0.0
    payload_offset: tuple = (0.0, 0.0, 0.0)  # mm, platform frame
    motor_inertia: float = 0.0
    rod_mass: float = 0.0
    gravity: tuple = (0.0, 0.0, -9.81)

    def inertia_model(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) with the inertia tensor of platform and payload (kg m^2, platform frame)
        equal to A + B r^2 for an outer platform radius r (m): only the plate depends on
        r, as m r^2 (1/8, 1/8, 1/4); the payload's parallel-axis terms do not."""
        one, two = (
            self.massprops(
                Design(0.5 * r / length_scale("mm"), r / length_scale("mm"))
            ).moving.inertia
            for r in (1.0, 2.0)
        )
        slope = (two - one) / 3.0
        return one - slope, slope

    def massprops(self, design: Design) -> MassProperties:
        """The moving parts for ``design`` (:meth:`MassProperties.of_design`, mm)."""
        return MassProperties.of_design(
            design,
            self.mass,
            self.payload,
            self.payload_offset,
            "mm",
            motor_inertia=self.motor_inertia,
            rod_mass=self.rod_mass,
            gravity=self.gravity,
        )


@dataclass(frozen=True)
class Requirements:
    """Constraints every task pose must meet (SI ratings; radians and mm inside).

    Reachability (every actuator and joint limit, no leg interference) is always required.
    """

    min_conditioning: float = 0.0
    leg_radius: float | None = None  # None: the core default, stroke / 40
    motor_margin: float = 0.0  # rad, kept from both ends of the motor range
    piston_margin: float = 0.0  # mm, kept from both ends of the piston range
    max_torque: float = math.inf  # N m
    max_force: float = math.inf  # N
    max_motor_speed: float = math.inf  # rad/s
    max_piston_speed: float = math.inf  # m/s
    min_stiffness: float = 0.0  # N/mm, the weakest translational stiffness (unloaded)

    def checked_design(self, design: Design) -> Design:
        """``design`` with its actuator ranges narrowed by the margins (for reachability)."""
        if self.motor_margin == 0.0 and self.piston_margin == 0.0:
            return design
        (mlo, mhi), (plo, phi) = design.motor_range, design.piston_range
        m, p = self.motor_margin, self.piston_margin
        if mhi - mlo <= 2 * m or phi - plo <= 2 * p:
            return design.with_changes(
                motor_range=(mlo, mlo + 1e-9), piston_range=(plo, plo + 1e-9)
            )
        return design.with_changes(motor_range=(mlo + m, mhi - m), piston_range=(plo + p, phi - p))

    @property
    def efforts_rated(self) -> bool:
        """True when a torque or force rating is given."""
        return math.isfinite(self.max_torque) or math.isfinite(self.max_force)

    @property
    def speeds_rated(self) -> bool:
        """True when a motor or piston speed rating is given."""
        return math.isfinite(self.max_motor_speed) or math.isfinite(self.max_piston_speed)


@dataclass(frozen=True)
class Motion:
    """A timed part of the task (trajectory or recording) and where its poses are."""

    name: str
    trajectory: Trajectory
    start: int  # index of its first pose in Task.poses


@dataclass(frozen=True)
class Task:
    """A checked design task (radians and mm; see the module docstring).

    Attributes
    ----------
    poses : array (N, 6)
        Every task pose, in the order: explicit list, recording, trajectory, workspace.
    sources : tuple of (name, start, stop)
        Which rows of ``poses`` came from which part of the task.
    motions : tuple of Motion
        The timed parts; all other poses are held at rest for the efforts.
    variables : dict
        Name -> (low, high) bounds (mm), in the order of ``DESIGN_VARIABLES``.
    fixed : dict
        Name -> value (mm) of the construction parameters that are not variables.
    objectives : tuple of str
        Names in :data:`hybridpm.optimize.objectives.OBJECTIVES`.
    """

    poses: np.ndarray
    sources: tuple
    motions: tuple
    variables: dict
    fixed: dict
    objectives: tuple
    load: Load | None = None
    requirements: Requirements = field(default_factory=Requirements)
    motor_sigma: float = math.radians(DEFAULT_MOTOR_SIGMA_DEG)
    piston_sigma: float = DEFAULT_PISTON_SIGMA_MM
    motor_stiffness: float = DEFAULT_MOTOR_STIFFNESS  # N m/rad
    piston_stiffness: float = DEFAULT_PISTON_STIFFNESS  # N/m
    volume_orientation: tuple = (0.0, 0.0, 0.0)
    volume_resolution: int = DEFAULT_VOLUME_RESOLUTION
    population: int = DEFAULT_POPULATION
    generations: int = DEFAULT_GENERATIONS
    seed: int = DEFAULT_SEED
    name: str = "task"

    @property
    def variable_names(self) -> tuple:
        """Names of the variables, in the order of a variable vector."""
        return tuple(self.variables)

    @property
    def bounds(self) -> np.ndarray:
        """Lower and upper bounds (2, n_var), mm."""
        return np.array(list(self.variables.values()), dtype=float).T

    def design(self, values) -> Design:
        """The design of a variable vector (n_var,) or a dict of variable values (mm).

        Raises ``ValueError`` for an invalid combination (e.g. outer <= inner radius).
        """
        if not isinstance(values, dict):
            values = dict(zip(self.variable_names, np.asarray(values, dtype=float), strict=True))
        params = {**self.fixed, **{k: float(v) for k, v in values.items()}}
        return Design(**params)

    def pose_source(self, index: int) -> tuple[str, int]:
        """The part of the task (name) that pose ``index`` belongs to and its index there."""
        for name, start, stop in self.sources:
            if start <= index < stop:
                return name, index - start
        raise IndexError(f"pose index {index} outside 0..{len(self.poses) - 1}")

    def with_search(self, population=None, generations=None, seed=None) -> Task:
        """A copy with other search settings (None keeps one), checked like the file's."""
        search = {
            "population": self.population if population is None else population,
            "generations": self.generations if generations is None else generations,
            "seed": self.seed if seed is None else seed,
        }
        return replace(self, **_search(search))


# -- reading ---------------------------------------------------------------------------


def load_task(source, folder: str | os.PathLike | None = None) -> Task:
    """A :class:`Task` from a path, the bytes or text of a JSON file, or a parsed dict.

    ``folder`` is what a relative ``recording`` path is relative to: by default the folder
    of the task file (or the current one for bytes, text and dicts).
    """
    if isinstance(source, dict):
        return parse_task(source, folder)
    if isinstance(source, bytes):
        try:
            source = source.decode("utf-8")
        except UnicodeDecodeError:
            raise TaskError("task: not UTF-8 text") from None
        return load_task(source, folder)
    if isinstance(source, os.PathLike) or (
        isinstance(source, str) and not source.lstrip().startswith("{")
    ):
        path = os.fspath(source)
        try:
            text = read_capped(path).decode("utf-8-sig")
        except OSError as exc:
            raise TaskError(f"cannot read {path}: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            raise TaskError(f"{path}: not UTF-8 text") from None
        except ValueError as exc:
            raise TaskError(f"{path}: {exc}") from None
        return load_task(text, os.path.dirname(os.path.abspath(path)) if folder is None else folder)
    if not isinstance(source, str):
        raise TypeError(f"cannot read a task from {type(source).__name__}")
    try:
        data = json.loads(source)
    except json.JSONDecodeError as exc:
        raise TaskError(
            f"task: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})"
        ) from None
    if not isinstance(data, dict):
        raise TaskError("task: must be a JSON object {...}")
    return parse_task(data, folder)


def parse_task(data: dict, folder: str | os.PathLike | None = None) -> Task:
    """A :class:`Task` from the parsed JSON object of a task file (see :func:`load_task`)."""
    unknown = [k for k in data if k not in _TOP_LEVEL]
    if unknown:
        raise TaskError(f"{unknown[0]}: unknown field; known fields are {', '.join(_TOP_LEVEL)}")
    _units(data.get("units"))
    variables, fixed = _variables(data), _fixed(data)
    home = _home(data, variables, fixed)
    parts: list[tuple[str, np.ndarray]] = []
    motions: list[tuple[str, Trajectory]] = []
    if "poses" in data:
        parts.append(("poses", _pose_list(data["poses"], "poses")))
    samples = data.get("samples")
    if samples is not None:
        samples = _integer("samples", samples, 2, MAX_SAMPLES)
    if "recording" in data:
        motions.append(("recording", _recording(data["recording"], samples, folder)))
    if "trajectory" in data:
        n = DEFAULT_TRAJECTORY_SAMPLES if samples is None else samples
        traj, _ = _spec(data["trajectory"], home, n, folder)
        motions.append(("trajectory", traj))
    for name, traj in motions:
        parts.append((name, traj.poses))
    if "workspace" in data:
        parts.append(("workspace", _workspace(data["workspace"])))
    if not parts:
        raise TaskError(
            "poses: the task has no poses to reach; give poses, recording, trajectory or workspace"
        )
    sources, start = [], 0
    for name, poses in parts:
        sources.append((name, start, start + len(poses)))
        start += len(poses)
    if start > MAX_POSES:
        raise TaskError(f"poses: {start} task poses in all, more than the {MAX_POSES} allowed")
    starts = {name: s for name, s, _ in sources}
    objectives = _objectives(data)
    load = _load(data["load"]) if "load" in data else None
    requirements = _requirements(data.get("requirements", {}))
    needs_load = [o for o in objectives if o in ("peak_torque", "peak_force")]
    if requirements.efforts_rated:
        needs_load.append("a torque or force rating")
    if needs_load and load is None:
        raise TaskError(f"load: required for {needs_load[0]} (give at least load.mass in kg)")
    if requirements.speeds_rated and not motions:
        raise TaskError("requirements: a speed rating needs a trajectory or a recording")
    return Task(
        poses=np.concatenate([p for _, p in parts]),
        sources=tuple(sources),
        motions=tuple(Motion(name, traj, starts[name]) for name, traj in motions),
        variables=variables,
        fixed=fixed,
        objectives=objectives,
        load=load,
        requirements=requirements,
        **_accuracy(data.get("accuracy", {})),
        **_stiffness(data.get("stiffness", {})),
        **_volume(data.get("workspace_volume", {})),
        **_search(data.get("search", {})),
        name=_text("name", data.get("name", "task")),
    )


def task_from_poses(
    poses,
    variables: dict,
    objectives,
    *,
    times=None,
    workspace: dict | None = None,
    **fields,
) -> Task:
    """A task built in code (the app's recording and workspace settings), checked like a file.

    Parameters
    ----------
    poses : array (N, 6)
        Poses in mm and **radians** (the core's units), e.g. a recording's.
    variables : dict
        Name -> [low, high] (mm), as in a task file.
    objectives : sequence of str
    times : array (N,), optional
        Sample times (s) of the poses: they are then a recorded motion (efforts along it).
    workspace : dict, optional
        The task file's ``workspace`` section (mm, degrees).
    **fields
        Any other task-file section (``requirements``, ``load``, ``fixed``, ``search``...).
    """
    arr = np.asarray(poses, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 6 or not np.all(np.isfinite(arr)):
        raise TaskError(f"poses: must be finite with shape (N, 6), got {np.shape(poses)}")
    shown = arr.copy()
    shown[:, 3:] = np.degrees(shown[:, 3:])
    data = {"variables": variables, "objectives": list(objectives), **fields}
    if workspace is not None:
        data["workspace"] = workspace
    if times is None:
        if len(arr):
            data["poses"] = shown.tolist()
    else:
        data["recording"] = {
            "times": np.asarray(times, dtype=float).tolist(),
            "poses": shown.tolist(),
        }
    return parse_task(data)


# -- sections --------------------------------------------------------------------------


def _number(name: str, value, unit: str, low: float = -math.inf, high: float = math.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TaskError(f"{name}: must be a number ({unit}), got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise TaskError(f"{name}: must be finite ({unit}), got {value!r}")
    if not low <= v <= high:
        raise TaskError(f"{name}: must lie in [{low:g}, {high:g}] ({unit}), got {value!r}")
    return v


def _positive(name: str, value, unit: str) -> float:
    v = _number(name, value, unit)
    if v <= 0:
        raise TaskError(f"{name}: must be positive ({unit}), got {value!r}")
    return v


def _integer(name: str, value, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise TaskError(f"{name}: must be an integer from {low} to {high}, got {value!r}")
    return value


def _text(name: str, value) -> str:
    if not isinstance(value, str):
        raise TaskError(f"{name}: must be a string, got {value!r}")
    return value


def _section(name: str, value, known: tuple) -> dict:
    if not isinstance(value, dict):
        raise TaskError(f"{name}: must be an object {{...}}, got {value!r}")
    unknown = [k for k in value if k not in known]
    if unknown:
        raise TaskError(f"{name}.{unknown[0]}: unknown field; known fields are {', '.join(known)}")
    return value


def _vector(name: str, value, size: int, unit: str) -> np.ndarray:
    if not isinstance(value, (list, tuple)) or len(value) != size:
        raise TaskError(f"{name}: must be a list of {size} numbers ({unit}), got {value!r}")
    return np.array([_number(f"{name}[{i}]", v, unit) for i, v in enumerate(value)])


def _units(units) -> None:
    if units is None:
        return
    _section("units", units, ("length", "angle"))
    for key, expected in (("length", "mm"), ("angle", "deg")):
        if key in units and units[key] != expected:
            raise TaskError(
                f"units.{key}: task files are in mm and degrees, got {units[key]!r} "
                f"(convert the values to {expected})"
            )


def _pose(name: str, pose) -> np.ndarray:
    """One pose [x, y, z, roll, pitch, yaw] in mm and degrees, as given (6,)."""
    if not isinstance(pose, (list, tuple)) or len(pose) != 6:
        raise TaskError(
            f"{name}: a pose is 6 numbers [x, y, z, roll, pitch, yaw] (mm, deg), got {pose!r}"
        )
    return np.array(
        [
            _angle(f"{name}[{k}]", v) if k >= 3 else _number(f"{name}[{k}]", v, "mm")
            for k, v in enumerate(pose)
        ]
    )


def _angle(name: str, value) -> float:
    v = _number(name, value, "deg")
    if abs(v) > 360.0:
        raise TaskError(f"{name}: {value!r} is not an angle in degrees (at most 360 in size)")
    return v


def _pose_list(value, name: str) -> np.ndarray:
    """Poses [x, y, z, roll, pitch, yaw] in mm and degrees as radians (N, 6)."""
    if not isinstance(value, list) or not value:
        raise TaskError(
            f"{name}: must be a non-empty list of [x, y, z, roll, pitch, yaw] (mm, deg)"
        )
    if len(value) > MAX_POSES:
        raise TaskError(f"{name}: more than {MAX_POSES} poses")
    return pose_from_display(np.array([_pose(f"{name}[{i}]", p) for i, p in enumerate(value)]))


def _variables(data: dict) -> dict:
    if "variables" not in data:
        raise TaskError('variables: required; give bounds such as {"inner_radius": [500, 1500]}')
    value = _section("variables", data["variables"], DESIGN_VARIABLES)
    if not value:
        raise TaskError("variables: name at least one of " + ", ".join(DESIGN_VARIABLES))
    out = {}
    for name in DESIGN_VARIABLES:
        if name not in value:
            continue
        bounds = value[name]
        key = f"variables.{name}"
        if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            raise TaskError(f"{key}: must be bounds [low, high] in mm, got {bounds!r}")
        lo, hi = (_positive(f"{key}[{i}]", b, "mm") for i, b in enumerate(bounds))
        if not lo < hi:
            raise TaskError(f"{key}: empty bounds, low {lo:g} is not below high {hi:g}")
        out[name] = (lo, hi)
    return out


def _fixed(data: dict) -> dict:
    value = _section("fixed", data.get("fixed", {}), DESIGN_VARIABLES)
    variables = data["variables"]
    both = [k for k in value if k in variables]
    if both:
        raise TaskError(f"fixed.{both[0]}: is also a variable; give it in one place only")
    fixed = {k: v for k, v in DEFAULT_FIXED.items() if k not in variables}
    for name, v in value.items():
        fixed[name] = _positive(f"fixed.{name}", v, "mm")
    _check_pairs(variables, fixed)
    return fixed


def _check_pairs(variables: dict, fixed: dict) -> None:
    """Impossible bounds: an outer radius that can never exceed its inner radius."""

    def span(name: str, follows: str | None = None) -> tuple[float, float]:
        if name in variables:
            return tuple(float(b) for b in variables[name])
        if name in fixed:
            return (fixed[name], fixed[name])
        return span(follows)

    for inner, outer, base_inner, base_outer in (
        ("inner_radius", "outer_radius", None, None),
        ("platform_inner_radius", "platform_outer_radius", "inner_radius", "outer_radius"),
    ):
        lo_in = span(inner, base_inner)[0]
        hi_out = span(outer, base_outer)[1]
        if not hi_out > lo_in:
            raise TaskError(
                f"variables: {outer} (at most {hi_out:g} mm) can never exceed {inner} "
                f"(at least {lo_in:g} mm); no design in the bounds is valid"
            )


def _home(data: dict, variables: dict, fixed: dict) -> np.ndarray:
    if "home" in data:
        return pose_from_display(_pose("home", data["home"]))
    if "stroke" in variables and "trajectory" in data:
        raise TaskError(
            "home: required when stroke is a variable: the trajectory moves about this pose "
            "[x, y, z, roll, pitch, yaw] (mm, deg)"
        )
    return np.array([0.0, 0.0, fixed.get("stroke", DEFAULT_FIXED["stroke"]), 0.0, 0.0, 0.0])


def _spec(spec, home: np.ndarray, samples: int | None, folder):
    try:
        return parse_spec(spec, None, samples, home=home, folder=folder)
    except ValueError as exc:
        raise TaskError(f"trajectory: {exc}") from None


def _recording(value, samples: int | None, folder) -> Trajectory:
    if isinstance(value, dict):
        _section("recording", value, ("times", "poses"))
        poses = _pose_list(value.get("poses"), "recording.poses")
        times = value.get("times")
        if not isinstance(times, list) or len(times) != len(poses):
            raise TaskError(f"recording.times: must be a list of {len(poses)} times (s)")
        t = np.array([_number(f"recording.times[{i}]", v, "s") for i, v in enumerate(times)])
        try:
            return from_samples(t, poses, samples)
        except ValueError as exc:
            raise TaskError(f"recording: {exc}") from None
    path = _text("recording", value)
    try:
        traj, _ = parse_spec("file:" + path, None, samples, home=np.zeros(6), folder=folder)
    except ValueError as exc:
        raise TaskError(f"recording: {exc}") from None
    return traj


_WORKSPACE_FIELDS = (
    "center",
    "size",
    "points",
    "orientations",
    "tilt",
    "tilt_directions",
    "ranges",
    "range_points",
)


def _workspace(value) -> np.ndarray:
    """The poses of a required workspace: a box grid times a set of orientations."""
    ws = _section("workspace", value, _WORKSPACE_FIELDS)
    if "center" not in ws or "size" not in ws:
        raise TaskError("workspace: needs center [x, y, z] and size (mm, a number for a cube)")
    center = _vector("workspace.center", ws["center"], 3, "mm")
    size = ws["size"]
    size = (
        np.full(3, _positive("workspace.size", size, "mm"))
        if not isinstance(size, list)
        else _vector("workspace.size", size, 3, "mm")
    )
    if np.any(size < 0):
        raise TaskError("workspace.size: must not be negative (mm)")
    points = _integer("workspace.points", ws.get("points", 3), 1, MAX_GRID_POINTS)
    grid = box_grid(center, size, points)
    rpy = _orientations(ws)
    if len(grid) * len(rpy) > MAX_POSES:
        raise TaskError(
            f"workspace: {len(grid)} positions x {len(rpy)} orientations is more than "
            f"{MAX_POSES} poses"
        )
    positions = np.repeat(grid, len(rpy), axis=0)
    return np.concatenate([positions, np.tile(rpy, (len(grid), 1))], axis=1)


def _orientations(ws: dict) -> np.ndarray:
    """(roll, pitch, yaw) in radians (K, 3): the list, the tilt cone and the range grid."""
    found = []
    if "orientations" in ws:
        rows = ws["orientations"]
        if not isinstance(rows, list) or not rows:
            raise TaskError(
                "workspace.orientations: must be a non-empty list of [roll, pitch, yaw] (deg)"
            )
        found.append(
            np.radians(
                [_orientation(f"workspace.orientations[{i}]", o) for i, o in enumerate(rows)]
            )
        )
    if "tilt" in ws:
        tilt = math.radians(_number("workspace.tilt", ws["tilt"], "deg", 0.0, 90.0))
        n = _integer("workspace.tilt_directions", ws.get("tilt_directions", 8), 1, MAX_ORIENTATIONS)
        azimuth = 2 * np.pi * np.arange(n) / n
        found.append(np.zeros((1, 3)))
        found.append(tilt_poses(np.zeros(3), azimuth, tilt)[:, 3:])
    if "ranges" in ws:
        ranges = _section("workspace.ranges", ws["ranges"], ("roll", "pitch", "yaw"))
        n = _integer("workspace.range_points", ws.get("range_points", 3), 1, MAX_GRID_POINTS)
        axes = []
        for name in ("roll", "pitch", "yaw"):
            lo, hi = (
                (
                    _number(f"workspace.ranges.{name}[{i}]", v, "deg", -360.0, 360.0)
                    for i, v in enumerate(ranges[name])
                )
                if isinstance(ranges.get(name), list) and len(ranges[name]) == 2
                else _bad_range(name, ranges)
            )
            axes.append(np.radians(np.linspace(lo, hi, n)) if hi > lo else np.radians([lo]))
        found.append(np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3))
    if not found:
        return np.zeros((1, 3))
    rpy = np.unique(np.round(np.concatenate(found), 12), axis=0)
    if len(rpy) > MAX_ORIENTATIONS:
        raise TaskError(f"workspace: more than {MAX_ORIENTATIONS} orientations")
    return rpy


def _orientation(name: str, value) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != 3:
        raise TaskError(f"{name}: must be [roll, pitch, yaw] (deg), got {value!r}")
    return [_angle(f"{name}[{k}]", v) for k, v in enumerate(value)]


def _bad_range(name: str, ranges: dict):
    if name not in ranges:
        return 0.0, 0.0
    raise TaskError(
        f"workspace.ranges.{name}: must be [low, high] in degrees, got {ranges[name]!r}"
    )


def _load(value) -> Load:
    known = ("mass", "payload", "payload_offset", "motor_inertia", "rod_mass", "gravity")
    load = _section("load", value, known)
    if "mass" not in load:
        raise TaskError("load.mass: required (platform mass in kg)")
    return Load(
        mass=_number("load.mass", load["mass"], "kg", 0.0),
        payload=_number("load.payload", load.get("payload", 0.0), "kg", 0.0),
        payload_offset=tuple(
            _vector("load.payload_offset", load.get("payload_offset", [0, 0, 0]), 3, "mm")
        ),
        motor_inertia=_number("load.motor_inertia", load.get("motor_inertia", 0.0), "kg m^2", 0.0),
        rod_mass=_number("load.rod_mass", load.get("rod_mass", 0.0), "kg", 0.0),
        gravity=tuple(_vector("load.gravity", load.get("gravity", [0, 0, -9.81]), 3, "m/s^2")),
    )


def _requirements(value) -> Requirements:
    known = (
        "min_conditioning",
        "leg_radius",
        "motor_margin",
        "piston_margin",
        "max_torque",
        "max_force",
        "max_motor_speed",
        "max_piston_speed",
        "min_stiffness",
    )
    req = _section("requirements", value, known)
    out = {}
    if "min_conditioning" in req:
        out["min_conditioning"] = _number(
            "requirements.min_conditioning",
            req["min_conditioning"],
            "inverse condition number",
            0.0,
            1.0,
        )
    if "min_stiffness" in req:
        out["min_stiffness"] = _number(
            "requirements.min_stiffness", req["min_stiffness"], "N/mm", 0.0
        )
    if "leg_radius" in req:
        out["leg_radius"] = _number("requirements.leg_radius", req["leg_radius"], "mm", 0.0)
    if "motor_margin" in req:
        out["motor_margin"] = math.radians(
            _number("requirements.motor_margin", req["motor_margin"], "deg", 0.0, 90.0)
        )
    if "piston_margin" in req:
        out["piston_margin"] = _number(
            "requirements.piston_margin", req["piston_margin"], "mm", 0.0
        )
    for name, unit in (
        ("max_torque", "N m"),
        ("max_force", "N"),
        ("max_motor_speed", "rad/s"),
        ("max_piston_speed", "m/s"),
    ):
        if name in req:
            out[name] = _positive(f"requirements.{name}", req[name], unit)
    return Requirements(**out)


def _objectives(data: dict) -> tuple:
    if "objectives" not in data:
        raise TaskError("objectives: required; choose from " + ", ".join(OBJECTIVES))
    value = data["objectives"]
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise TaskError("objectives: must be a non-empty list of names: " + ", ".join(OBJECTIVES))
    for i, name in enumerate(value):
        if name not in OBJECTIVES:
            raise TaskError(
                f"objectives[{i}]: unknown objective {name!r}; choose from " + ", ".join(OBJECTIVES)
            )
    if len(set(value)) != len(value):
        raise TaskError("objectives: an objective is listed twice")
    return tuple(value)


def _accuracy(value) -> dict:
    acc = _section("accuracy", value, ("motor_sigma", "piston_sigma"))
    return {
        "motor_sigma": math.radians(
            _number(
                "accuracy.motor_sigma", acc.get("motor_sigma", DEFAULT_MOTOR_SIGMA_DEG), "deg", 0.0
            )
        ),
        "piston_sigma": _number(
            "accuracy.piston_sigma", acc.get("piston_sigma", DEFAULT_PISTON_SIGMA_MM), "mm", 0.0
        ),
    }


def _stiffness(value) -> dict:
    k = _section("stiffness", value, ("motor", "piston"))
    return {
        "motor_stiffness": _positive(
            "stiffness.motor", k.get("motor", DEFAULT_MOTOR_STIFFNESS), "N m/rad"
        ),
        "piston_stiffness": _positive(
            "stiffness.piston", k.get("piston", DEFAULT_PISTON_STIFFNESS), "N/m"
        ),
    }


def _volume(value) -> dict:
    vol = _section("workspace_volume", value, ("orientation", "resolution"))
    rpy = _vector("workspace_volume.orientation", vol.get("orientation", [0, 0, 0]), 3, "deg")
    return {
        "volume_orientation": tuple(np.radians(rpy)),
        "volume_resolution": _integer(
            "workspace_volume.resolution", vol.get("resolution", DEFAULT_VOLUME_RESOLUTION), 4, 64
        ),
    }


def _search(value) -> dict:
    s = _section("search", value, ("population", "generations", "seed"))
    return {
        "population": _integer(
            "search.population", s.get("population", DEFAULT_POPULATION), 4, MAX_POPULATION
        ),
        "generations": _integer(
            "search.generations", s.get("generations", DEFAULT_GENERATIONS), 1, MAX_GENERATIONS
        ),
        "seed": _integer("search.seed", s.get("seed", DEFAULT_SEED), 0, 2**32 - 1),
    }
