"""Check a motion before it runs: limits, leg interference, singularities, actuator speeds.

Every sample is checked against :func:`hybridpm.analysis.limits.check_limits` (actuator
and joint ranges, legs touching), against the conditioning of the Jacobian (a sample
whose inverse condition number is below ``min_conditioning`` is near a singularity) and,
between consecutive samples, for a singularity crossed on the way: a sign change of
det J_x (first kind) or of a motor leg's J_q entry (second kind).  Optional speed limits
apply to the actuator rates.  The report names the first bad sample, its time and the
reasons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics.jacobian import conditioning_from, constraint_jacobians, inverse_velocity
from ..model.design import Design
from ..model.legs import ACTUATOR_NAMES
from ..model.units import actuator_to_display
from .limits import check_limits

#: Default inverse condition number below which a sample counts as near a singularity.
MIN_CONDITIONING = 1e-3


@dataclass(frozen=True)
class TrajectoryCheck:
    """Result of :func:`check_trajectory`.

    Attributes
    ----------
    ok : bool
    first_bad : int or None
        Index of the first bad sample (for a crossing: the sample after it).
    time : float or None
        Its time (s).
    reasons : list of str
        Why that sample is bad (readable, degrees and lengths).
    bad_samples : int
        How many samples are bad.
    min_conditioning : float
        Smallest inverse condition number along the motion, at ``min_conditioning_time``.
    min_conditioning_time : float
    """

    ok: bool
    first_bad: int | None
    time: float | None
    reasons: list
    bad_samples: int
    min_conditioning: float
    min_conditioning_time: float


def check_trajectory(
    design: Design,
    times,
    poses,
    *,
    twists=None,
    leg_radius: float | None = None,
    min_conditioning: float = MIN_CONDITIONING,
    max_motor_speed: float = math.inf,
    max_piston_speed: float = math.inf,
) -> TrajectoryCheck:
    """Check platform poses (N, 6) at ``times`` (N,) before they run.

    ``twists`` (N, 6), the platform twists, are needed for the speed limits (rad/s for the
    motors, length/s for the pistons).
    """
    t = np.asarray(times, dtype=float)
    x = np.asarray(poses, dtype=float)
    if x.ndim != 2 or x.shape != (t.size, 6):
        raise ValueError(f"poses must have shape ({t.size}, 6), got {x.shape}")
    limits = check_limits(design, x, leg_radius)
    jx, jq = constraint_jacobians(design, x)
    inv_cond = conditioning_from(jx, jq, design.characteristic_length)[0]
    bad = ~limits.ok | (inv_cond < min_conditioning)
    with np.errstate(invalid="ignore"):
        det = np.linalg.det(jx)
        crossed = np.zeros(t.size, dtype=bool)
        crossed[1:] = (np.sign(det[1:]) * np.sign(det[:-1]) < 0) | np.any(
            np.sign(jq[1:, :3]) * np.sign(jq[:-1, :3]) < 0, axis=1
        )
    bad |= crossed
    speed = np.zeros((t.size, 6))
    limit = np.array([max_motor_speed] * 3 + [max_piston_speed] * 3)
    if np.any(np.isfinite(limit)):
        if twists is None:
            raise ValueError("speed limits need the twists of the motion")
        speed = np.abs(inverse_velocity(design, x, twists))
        bad |= np.any(speed > limit, axis=1)
    worst = int(np.argmin(inv_cond))
    if not bad.any():
        return TrajectoryCheck(True, None, None, [], 0, float(inv_cond[worst]), float(t[worst]))
    i = int(np.argmax(bad))
    reasons = list(limits.reasons(i))
    if inv_cond[i] < min_conditioning:
        reasons.append(
            f"near a singularity: inverse condition number {inv_cond[i]:.3g} is below {min_conditioning:g}"
        )
    if crossed[i]:
        reasons.append(f"crosses a singularity between t = {t[i - 1]:.6g} s and t = {t[i]:.6g} s")
    for k in np.flatnonzero(speed[i] > limit):
        unit = "deg/s" if k < 3 else "length/s"
        reasons.append(
            f"{ACTUATOR_NAMES[k]} speed {actuator_to_display(k, speed[i, k]):.4g} {unit} is above "
            f"the maximum {actuator_to_display(k, limit[k]):.4g} {unit}"
        )
    return TrajectoryCheck(
        False, i, float(t[i]), reasons, int(bad.sum()), float(inv_cond[worst]), float(t[worst])
    )
