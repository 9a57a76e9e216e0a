"""What the app knows about one pose, computed once and read by every view."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hybridpm.kinematics.inverse import Reachability, inverse_kinematics, reachability
from hybridpm.kinematics.jacobian import (
    SINGULARITY_CLASSES,
    SINGULARITY_TOL,
    conditioning_from,
    constraint_jacobians,
    nearest_singularity,
    singularity_codes,
)
from hybridpm.kinematics.tracking import KnownPose
from hybridpm.model.design import Design

#: Inverse condition number below which a pose counts as near a singularity (warning).
NEAR = 0.05


def _frozen(values) -> np.ndarray:
    out = np.array(values, dtype=float)
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class PoseState:
    """A pose of a design with everything several views need of it.

    Attributes
    ----------
    design : Design
    pose : array (6,)
        (x, y, z, roll, pitch, yaw): design length unit and radians; read-only.
    actuators : array (6,)
        Motors 1-3 (rad) and pistons 1-3 (length); read-only.
    reach : Reachability
        The actuator and joint limits (:func:`hybridpm.reachability`).
    jx, jq : arrays (6, 6) and (6,)
        The constraint Jacobians (:func:`hybridpm.constraint_jacobians`), read-only.
    inverse_condition : float
        Of the homogeneous Jacobian: 1 best, 0 singular.
    kind : str
        Singularity class ("none", "first kind", "second kind", "combined").
    near : str
        The kind of singularity the pose is at or near (inverse condition number below
        :data:`NEAR`), "" when it is not near one.
    tracked : KnownPose or None
        What the live step that reached the pose knew of it (see :meth:`of`), else None.
    """

    design: Design
    pose: np.ndarray
    actuators: np.ndarray
    reach: Reachability
    jx: np.ndarray
    jq: np.ndarray
    inverse_condition: float
    kind: str
    near: str
    tracked: KnownPose | None = None

    @classmethod
    def of(cls, design: Design, pose, actuators=None, known: KnownPose | None = None):
        """The state of ``pose`` (6,); ``actuators`` when known (e.g. from the forward
        kinematics of an actuator move), else its inverse kinematics; ``known`` (of
        ``pose``, an actuator step's) gives the actuators, the Jacobians and the limits, and
        what the step found of it: its conditioning, and no singularity class at a margin
        at least :data:`~hybridpm.kinematics.jacobian.SINGULARITY_TOL` (none then at that
        tolerance either)."""
        pose = _frozen(pose)
        if known is not None:
            actuators = known.actuators
        q = inverse_kinematics(design, pose) if actuators is None else actuators
        q = _frozen(q)
        length = design.characteristic_length
        with np.errstate(invalid="ignore", divide="ignore"):
            if known is None:
                jx, jq = constraint_jacobians(design, pose, q)
            else:
                jx, jq = known.jx, known.jq
            if known is not None and known.inverse_condition is not None:
                inverse_condition = known.inverse_condition
            else:
                inverse_condition = float(conditioning_from(jx, jq, length)[0])
        if known is not None and known.passed(SINGULARITY_TOL):
            code = 0
        else:
            code = singularity_codes(jx[None], jq[None, :3], length, SINGULARITY_TOL)[0]
        kind = SINGULARITY_CLASSES[code]
        near = kind if kind != "none" else ""
        if not near and inverse_condition < NEAR:
            near = nearest_singularity(jx, jq[:3], length)
        reach = None if known is None else known.reach
        if reach is None:
            reach = reachability(design, pose)
        jx, jq = _frozen(jx), _frozen(jq)
        return cls(design, pose, q, reach, jx, jq, inverse_condition, kind, near, known)

    @property
    def known(self) -> KnownPose:
        """The pose with its actuators, Jacobians, limits and conditioning (and the checks of
        the live step that reached it), for a live step from it."""
        if self.tracked is not None:
            if self.tracked.reach is None:  # a step that did not check the limits
                return dataclasses.replace(self.tracked, reach=self.reach)
            return self.tracked
        return KnownPose(
            self.pose, self.actuators, self.jx, self.jq, self.reach,
            inverse_condition=self.inverse_condition,
        )  # fmt: skip

    @property
    def reachable(self) -> bool:
        """True when every actuator and joint is within its limits."""
        return bool(self.reach.ok[0])

    @property
    def reasons(self) -> list[str]:
        """Why the pose is out of limits (empty when it is reachable)."""
        return self.reach.reasons(0)

    @property
    def bad_legs(self) -> np.ndarray:
        """(6,) bool: the legs with an actuator or a joint out of its limits."""
        return self.reach.legs(0)

    @cached_property
    def forward_jacobian(self) -> np.ndarray | None:
        """J (6, 6) with twist = J qdot; None at a singular pose."""
        if self.kind != "none" or not np.all(np.isfinite(self.jx)):
            return None
        try:
            return np.linalg.solve(self.jx, np.eye(6)) * self.jq[None, :]
        except np.linalg.LinAlgError:
            return None

    def warning(self) -> str:
        """The singularity warning for this pose ("" when it is not near one)."""
        if self.kind != "none":
            return f"The pose is at {_named(self.kind)}"
        if self.near:
            return (
                f"The pose is near {_named(self.near)} "
                f"(inverse condition number {self.inverse_condition:.3f} < {NEAR:g})"
            )
        return ""


def _named(kind: str) -> str:
    if kind == "none":  # no class even at the widest tolerance: say only that it is near
        return "a singularity"
    if kind == "combined":
        return "a combined singularity (first and second kind)"
    return f"a singularity of the {kind}"


def pose_ranges(design: Design) -> np.ndarray:
    """The poses a user may set, (6, 2) [min, max] per entry (length unit and radians):
    x and y within the stroke, z from 0 to twice the stroke, every angle within +-180 deg."""
    s = design.stroke
    return np.array([(-s, s), (-s, s), (0.0, 2 * s)] + [(-math.pi, math.pi)] * 3)
