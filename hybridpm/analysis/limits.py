"""Limits model: actuator ranges, passive joint ranges and leg-to-leg interference.

A pose is reachable when :func:`hybridpm.kinematics.inverse.reachability` accepts it (motor
readings, piston readings, passive leg lengths, U-joint angles, spherical-joint cones) and
no two legs touch (:mod:`.interference`).

Two paths give the same answer: :func:`check_limits` here names every violated limit of
every pose (for people); :mod:`.reachable` only says yes or no, chunked and with the
trigonometry replaced by comparisons of cosines (for workspaces of a million poses).

The *Stewart counterpart* of a design (:func:`stewart_counterpart`) is the standard 6-UPS
platform on the same anchor points with six pistons of the same range: the motor-angle limit
disappears and the motor legs' lengths take the piston range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics.inverse import reachability
from ..model.design import Design
from ..model.legs import ACTUATOR_NAMES, PISTON_LEGS
from ..model.pose import as_batch
from .interference import LEG_PAIRS, leg_clearances

#: Default leg radius as a fraction of the stroke (a 2000 mm stroke gives 50 mm legs).
LEG_RADIUS_PER_STROKE = 1.0 / 40.0


def default_leg_radius(design: Design) -> float:
    """Leg radius used when none is given: ``LEG_RADIUS_PER_STROKE`` times the stroke."""
    return LEG_RADIUS_PER_STROKE * design.stroke


def stewart_counterpart(design: Design) -> Design:
    """The 6-UPS Stewart platform on the same anchors: six pistons of the piston range.

    The motor legs become pistons: their angle about the radial axis is free (motor range
    (-pi, pi)) and their length takes the piston range.  Passive joint ranges are kept.
    """
    return design.with_changes(
        motor_range=(-math.pi, math.pi), leg_length_range=tuple(design.piston_range)
    )


def leg_radius_arg(design: Design, leg_radius: float | None) -> float:
    """The leg radius to use: the default for None, else a number from 0 to
    :attr:`Design.max_extent`; ValueError naming ``leg_radius`` otherwise."""
    if leg_radius is None:
        return default_leg_radius(design)
    radius = float(leg_radius)
    if not (math.isfinite(radius) and radius >= 0.0):
        raise ValueError(f"leg_radius must be a finite number >= 0, got {leg_radius!r}")
    design.check_extent("leg_radius", radius)
    return radius


@dataclass(frozen=True)
class LimitReport:
    """Which limits a batch of poses violates, leg interference included.

    Attributes
    ----------
    ok : array (N,) of bool
        True where the pose is reachable.
    violations : dict
        Limit name -> (N,) bool, True where violated; only limits violated somewhere are
        listed.  Names are those of :func:`hybridpm.kinematics.reachability` plus
        ``"Legs i-j collide"`` (legs numbered 1..6).
    clearances : array (N, 15)
        Leg-axis distances of :func:`leg_clearances`.
    leg_radius : float
    """

    ok: np.ndarray
    violations: dict
    clearances: np.ndarray
    leg_radius: float
    _joints: object
    _renames: dict

    def reasons(self, index: int = 0) -> list[str]:
        """Readable reasons why pose ``index`` is unreachable (empty when reachable)."""
        out = []
        for text in self._joints.reasons(index):
            name, _, rest = text.partition(":")
            out.append(f"{self._renames.get(name, name)}:{rest}")
        for k, (i, j) in enumerate(LEG_PAIRS):
            gap = self.clearances[index, k]
            if gap < 2.0 * self.leg_radius:
                out.append(
                    f"Legs {i + 1}-{j + 1} collide: axis distance {gap:.2f} is below "
                    f"2 x leg radius {2.0 * self.leg_radius:.2f}"
                )
        return out


def check_limits(
    design: Design, poses, leg_radius: float | None = None, *, stewart: bool = False
) -> LimitReport:
    """Every limit of poses (6,) or (N, 6), with the name of each one that fails.

    Parameters
    ----------
    design : Design
    poses : array (6,) or (N, 6)
    leg_radius : float, optional
        Radius of the leg cylinders (length); default :func:`default_leg_radius`; 0 turns
        the interference check off.
    stewart : bool
        Check the Stewart counterpart (:func:`stewart_counterpart`) instead; its legs'
        lengths are then all named ``"Leg v length"``.
    """
    radius = leg_radius_arg(design, leg_radius)
    if stewart:
        design = stewart_counterpart(design)
    arr, _ = as_batch(poses, 6)
    joints = reachability(design, arr)
    finite = np.all(np.isfinite(arr), axis=1)
    clear = leg_clearances(design, np.where(finite[:, None], arr, design.reset_pose))
    clear = clear.reshape(arr.shape[0], len(LEG_PAIRS))
    clear[~finite] = np.nan
    violations = dict(joints.violations)
    renames = {}
    if stewart:
        renames = {ACTUATOR_NAMES[3 + k]: f"Leg {v + 1} length" for k, v in enumerate(PISTON_LEGS)}
        violations = {renames.get(name, name): mask for name, mask in violations.items()}
    collide = clear < 2.0 * radius
    for k, (i, j) in enumerate(LEG_PAIRS):
        if collide[:, k].any():
            violations[f"Legs {i + 1}-{j + 1} collide"] = collide[:, k]
    ok = joints.ok & ~np.any(collide, axis=1)
    return LimitReport(ok, violations, clear, radius, joints, renames)
