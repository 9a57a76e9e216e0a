"""The designs of a batch as arrays: what the batch evaluation reads of each design.

A search population is a matrix of variable vectors; building a :class:`~hybridpm.model.
design.Design` and its derived data for each (about half a millisecond) would cost more
than evaluating it.  :func:`task_designs` makes the arrays for all of them at once, exactly
as ``task.design(x).derived`` and the task's checked design would give them (the tests
compare the two); :meth:`DesignArrays.of_designs` reads them from ``Design`` objects of any
geometry.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..analysis.limits import LEG_RADIUS_PER_STROKE, leg_radius_arg
from ..analysis.reachable import LimitBounds, limit_arrays
from ..model.derived import axis_frames
from ..model.design import Design
from ..model.legs import RADIAL_AXES


@dataclass(frozen=True)
class DesignArrays:
    """Per-design constants of D designs (design axis first; lengths in mm).

    Attributes
    ----------
    base, platform : arrays (D, 6, 3)
        B_v and p_v, legs 1..6.
    tangents, normals : arrays (D, 6, 3)
        The leg frames e1, e2 (:mod:`hybridpm.model.derived`).
    length : array (D,)
        The characteristic length (outer platform radius).
    limits : LimitBounds
        The lean limit checks of the designs checked against the task (margins applied),
        interference included.
    flat, planar : bool
        Every p_v has z' = 0; every B_v has z = 0 (for all D designs).
    """

    base: np.ndarray
    platform: np.ndarray
    tangents: np.ndarray
    normals: np.ndarray
    length: np.ndarray
    limits: LimitBounds
    flat: bool
    planar: bool

    def __len__(self) -> int:
        return len(self.length)

    @property
    def footprint(self) -> np.ndarray:
        """Largest distance of a base joint from the base axis (D,), mm."""
        return np.max(np.hypot(self.base[:, :, 0], self.base[:, :, 1]), axis=1)

    @classmethod
    def of_designs(cls, designs: list[Design], requirements) -> DesignArrays:
        """The arrays of ``designs`` checked against ``requirements`` (a task's)."""
        data = [d.derived for d in designs]
        radii = [leg_radius_arg(d, requirements.leg_radius) for d in designs]
        limits = limit_arrays([requirements.checked_design(d) for d in designs])
        return cls._make(
            np.array([x.base_points for x in data]),
            np.array([x.platform_points for x in data]),
            limits,
            np.array([d.characteristic_length for d in designs]),
            np.array(radii),
        )

    @classmethod
    def _make(cls, base, platform, limits: dict, length, radii) -> DesignArrays:
        return cls(
            base=base,
            platform=platform,
            tangents=limits["tangents"],
            normals=limits["normals"],
            length=length,
            limits=LimitBounds.from_arrays(limits, radii),
            flat=bool(np.all(platform[:, :, 2] == 0.0)),
            planar=bool(np.all(base[:, :, 2] == 0.0)),
        )


_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Design)}
_TANGENTS, _NORMALS = axis_frames(RADIAL_AXES.copy())


def parameters(task, X: np.ndarray) -> tuple[np.ndarray, dict]:
    """Which variable vectors X (n, n_var) make a valid design, and the construction
    parameters (mm) of every vector: name -> (n,) (the platform radii default to the base
    radii, as in :class:`~hybridpm.model.design.Design`)."""
    X = np.asarray(X, dtype=float)
    n = len(X)
    values = {name: np.full(n, float(v)) for name, v in task.fixed.items()}
    for k, name in enumerate(task.variable_names):
        values[name] = X[:, k]
    values.setdefault("platform_inner_radius", values["inner_radius"])
    values.setdefault("platform_outer_radius", values["outer_radius"])
    finite = np.all([np.isfinite(v) & (v > 0) for v in values.values()], axis=0)
    valid = (
        finite
        & (values["outer_radius"] > values["inner_radius"])
        & (values["platform_outer_radius"] > values["platform_inner_radius"])
    )
    return valid, values


def task_designs(task, X: np.ndarray) -> tuple[np.ndarray, DesignArrays | None]:
    """Which of the variable vectors X (n, n_var) make valid designs (n,) bool, and the
    arrays of those designs (None when none is valid): the same as
    ``DesignArrays.of_designs([task.design(x) for x in X[valid]], task.requirements)``."""
    valid, values = parameters(task, X)
    if not valid.any():
        return valid, None
    v = {name: a[valid] for name, a in values.items()}
    count = int(valid.sum())
    stroke = v["stroke"]

    def rings(inner: np.ndarray, outer: np.ndarray) -> np.ndarray:
        radii = np.stack([inner, outer, inner, outer, inner, outer], axis=1)
        return RADIAL_AXES[None] * radii[:, :, None]

    def pairs(name: str) -> np.ndarray:
        return np.broadcast_to(np.asarray(_DEFAULTS[name], dtype=float), (count, 2)).copy()

    # Design's own defaults: pistons (0.5 S, 1.5 S), the passive legs as the pistons.
    pistons = np.stack([0.5 * stroke, 1.5 * stroke], axis=1)
    limits = {
        "piston_range": pistons,
        "leg_length_range": pistons.copy(),
        "ujoint_range": pairs("ujoint_range"),
        "sphere_cone": np.full(count, _DEFAULTS["sphere_cone"]),
        "motor_range": pairs("motor_range"),
        "offsets": np.zeros((count, 6)),
        "joint_axes": np.broadcast_to(RADIAL_AXES, (count, 6, 3)),
        "tangents": np.broadcast_to(_TANGENTS, (count, 6, 3)),
        "normals": np.broadcast_to(_NORMALS, (count, 6, 3)),
    }
    req = task.requirements
    _apply_margins(limits, req)
    # The core's default leg radius (analysis.limits.default_leg_radius) follows the stroke.
    radii = (
        LEG_RADIUS_PER_STROKE * stroke
        if req.leg_radius is None
        else np.full(count, float(req.leg_radius))
    )
    arrays = DesignArrays._make(
        rings(v["inner_radius"], v["outer_radius"]),
        rings(v["platform_inner_radius"], v["platform_outer_radius"]),
        limits,
        v["platform_outer_radius"].copy(),
        radii,
    )
    return valid, arrays


def _apply_margins(limits: dict, req) -> None:
    """The ranges of :meth:`Requirements.checked_design` (in place): the motor and piston
    ranges narrowed by the margins, or closed to a sliver where they do not fit."""
    m, p = req.motor_margin, req.piston_margin
    if m == 0.0 and p == 0.0:
        return
    motor, pistons = limits["motor_range"], limits["piston_range"]
    closed = (motor[:, 1] - motor[:, 0] <= 2 * m) | (pistons[:, 1] - pistons[:, 0] <= 2 * p)
    narrowed_m = np.stack([motor[:, 0] + m, motor[:, 1] - m], axis=1)
    narrowed_p = np.stack([pistons[:, 0] + p, pistons[:, 1] - p], axis=1)
    sliver_m = np.stack([motor[:, 0], motor[:, 0] + 1e-9], axis=1)
    sliver_p = np.stack([pistons[:, 0], pistons[:, 0] + 1e-9], axis=1)
    limits["motor_range"] = np.where(closed[:, None], sliver_m, narrowed_m)
    limits["piston_range"] = np.where(closed[:, None], sliver_p, narrowed_p)
