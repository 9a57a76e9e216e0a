"""Platform trajectories: poses with their first and second time derivatives.

A trajectory holds sample times (s) and, per sample, the pose (x, y, z, roll, pitch, yaw) with
its rate and acceleration in the same coordinates (lengths in the design unit, radians).
Twists (v, omega) and their rates (a, alpha) in the base frame follow from them exactly:
omega = E(pose) (roll', pitch', yaw') and alpha = E (roll'', ...) + E' (roll', ...).

The generators are analytic; :func:`from_samples` differentiates a recorded pose sequence
(for example from an ``.ikd`` file) through an interpolating cubic spline, so its rates and
accelerations are the exact derivatives of one smooth curve through the samples.

A generated or resampled trajectory, and a recording kept at its own times, holds at most
``MAX_SAMPLES`` (100,000) samples: the inverse dynamics of one sample takes about 3 kB.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.pose import as_batch, euler_rate_matrix
from .jacobian import twist_from_pose_rate

#: Most samples of a generated, resampled or recorded trajectory (see the module docstring).
MAX_SAMPLES = 100_000
#: Names of the six pose coordinates, for :func:`sine`.
COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Trajectory:
    """Sampled platform motion.

    Attributes
    ----------
    times : array (N,)
        Strictly increasing sample times (s).
    poses, pose_rates, pose_accelerations : array (N, 6)
        Pose, d pose / dt and d^2 pose / dt^2 (design length unit, radians, seconds).
    """

    times: np.ndarray
    poses: np.ndarray
    pose_rates: np.ndarray
    pose_accelerations: np.ndarray

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        if times.ndim != 1 or times.size < 1 or not np.all(np.isfinite(times)):
            raise ValueError("times must be a non-empty 1-d array of finite numbers")
        if np.any(np.diff(times) <= 0):
            raise ValueError("times must be strictly increasing")
        object.__setattr__(self, "times", times)
        for name in ("poses", "pose_rates", "pose_accelerations"):
            arr = np.array(getattr(self, name), dtype=float)
            if arr.shape != (times.size, 6) or not np.all(np.isfinite(arr)):
                raise ValueError(
                    f"{name} must be finite with shape ({times.size}, 6), got {arr.shape}"
                )
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return self.times.size

    @property
    def twists(self) -> np.ndarray:
        """Twists (v, omega) in the base frame, (N, 6)."""
        return twist_from_pose_rate(self.poses, self.pose_rates)

    @property
    def twist_rates(self) -> np.ndarray:
        """Twist rates (a, alpha): acceleration of the platform origin and angular acceleration."""
        euler_rates = self.pose_rates[:, 3:]
        alpha = np.einsum(
            "nij,nj->ni", euler_rate_matrix(self.poses), self.pose_accelerations[:, 3:]
        )
        alpha += np.einsum(
            "nij,nj->ni", _euler_rate_matrix_rate(self.poses, euler_rates), euler_rates
        )
        return np.concatenate([self.pose_accelerations[:, :3], alpha], axis=1)


def _euler_rate_matrix_rate(poses: np.ndarray, euler_rates: np.ndarray) -> np.ndarray:
    """Time derivative of ``euler_rate_matrix`` along the motion, (N, 3, 3)."""
    pitch, yaw = poses[:, 4], poses[:, 5]
    dp, dy = euler_rates[:, 1], euler_rates[:, 2]
    cp, sp, cy, sy = np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    out = np.zeros((poses.shape[0], 3, 3))
    out[:, 0, 0] = -sy * cp * dy - cy * sp * dp
    out[:, 1, 0] = cy * cp * dy - sy * sp * dp
    out[:, 2, 0] = -cp * dp
    out[:, 0, 1] = -cy * dy
    out[:, 1, 1] = -sy * dy
    return out


def _times(duration: float, samples: int) -> np.ndarray:
    if not (
        isinstance(duration, (int, float, np.number)) and math.isfinite(duration) and duration > 0
    ):
        raise ValueError(f"duration must be positive and finite, got {duration!r}")
    if (
        isinstance(samples, bool)
        or not isinstance(samples, (int, np.integer))
        or not 2 <= samples <= MAX_SAMPLES
    ):
        raise ValueError(f"samples must be an integer from 2 to {MAX_SAMPLES:,}, got {samples!r}")
    return np.linspace(0.0, float(duration), int(samples))


def _pose(name: str, value) -> np.ndarray:
    arr, single = as_batch(value, 6, name)
    if not single or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 6 finite numbers, got {value!r}")
    return arr[0]


def _finite(name: str, value) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float, np.number))
        or not math.isfinite(value)
    ):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def hold(pose, duration: float, samples: int = 2) -> Trajectory:
    """The platform at rest in ``pose`` for ``duration`` seconds."""
    t = _times(duration, samples)
    zeros = np.zeros((t.size, 6))
    return Trajectory(t, np.tile(_pose("pose", pose), (t.size, 1)), zeros, zeros)


def quintic(start, goal, duration: float, samples: int = 201) -> Trajectory:
    """Rest-to-rest motion from ``start`` to ``goal`` (poses (6,)) in ``duration`` seconds.

    Every pose coordinate follows s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / duration,
    so velocity and acceleration are zero at both ends.
    """
    a, b = _pose("start", start), _pose("goal", goal)
    t = _times(duration, samples)
    tau = t / t[-1]
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / t[-1]
    dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / t[-1] ** 2
    delta = b - a
    return Trajectory(t, a + s[:, None] * delta, ds[:, None] * delta, dds[:, None] * delta)


def circle(
    center, radius: float, period: float, samples: int = 201, turns: float = 1.0
) -> Trajectory:
    """Uniform horizontal circle of ``radius`` (design unit) about ``center`` (pose (6,)).

    The platform origin starts at ``center`` + (radius, 0, 0) and turns anticlockwise seen
    from above, once per ``period`` seconds, for ``turns`` turns; orientation is held.
    """
    c = _pose("center", center)
    r = _finite("radius", radius)
    if r <= 0:
        raise ValueError(f"radius must be positive, got {radius!r}")
    period = _finite("period", period)
    if period <= 0:
        raise ValueError(f"period must be positive, got {period!r}")
    turns = _finite("turns", turns)
    if turns <= 0:
        raise ValueError(f"turns must be positive, got {turns!r}")
    t = _times(period * turns, samples)
    w = 2 * np.pi / period
    phase = w * t
    cos, sin = np.cos(phase), np.sin(phase)
    poses = np.tile(c, (t.size, 1))
    rates = np.zeros_like(poses)
    accels = np.zeros_like(poses)
    poses[:, 0] += r * cos
    poses[:, 1] += r * sin
    rates[:, 0], rates[:, 1] = -r * w * sin, r * w * cos
    accels[:, 0], accels[:, 1] = -r * w * w * cos, -r * w * w * sin
    return Trajectory(t, poses, rates, accels)


def sine(
    center, coordinate, amplitude: float, frequency: float, duration: float, samples: int = 201
) -> Trajectory:
    """``center`` + amplitude sin(2 pi frequency t) in one pose coordinate.

    ``coordinate`` is an index 0..5 or a name of ``COORDINATES``; ``amplitude`` in the
    design unit or radians, ``frequency`` in Hz.
    """
    c = _pose("center", center)
    if isinstance(coordinate, str):
        if coordinate not in COORDINATES:
            raise ValueError(
                f"unknown coordinate {coordinate!r}; use one of {', '.join(COORDINATES)}"
            )
        index = COORDINATES.index(coordinate)
    elif (
        isinstance(coordinate, (int, np.integer))
        and not isinstance(coordinate, bool)
        and 0 <= coordinate < 6
    ):
        index = int(coordinate)
    else:
        raise ValueError(
            f"coordinate must be 0..5 or one of {', '.join(COORDINATES)}, got {coordinate!r}"
        )
    amp = _finite("amplitude", amplitude)
    freq = _finite("frequency", frequency)
    if freq <= 0:
        raise ValueError(f"frequency must be positive, got {frequency!r}")
    t = _times(duration, samples)
    w = 2 * np.pi * freq
    poses = np.tile(c, (t.size, 1))
    rates = np.zeros_like(poses)
    accels = np.zeros_like(poses)
    poses[:, index] += amp * np.sin(w * t)
    rates[:, index] = amp * w * np.cos(w * t)
    accels[:, index] = -amp * w * w * np.sin(w * t)
    return Trajectory(t, poses, rates, accels)


def from_samples(times, poses, samples: int | None = None) -> Trajectory:
    """A trajectory through recorded poses, differentiated through a cubic spline.

    Parameters
    ----------
    times : array (N,)
        Non-decreasing times (s).  A sample that repeats the time and pose of the one
        before it is dropped (a recorder may write one twice); a different pose at the same
        time is a jump and is rejected.  At least 2 distinct times.
    poses : array (N, 6)
        Recorded poses (design unit, radians); angles are unwrapped before interpolation, so
        the result may leave [-pi, pi) but never jumps.
    samples : int, optional
        Resample on this many evenly spaced times (2 to ``MAX_SAMPLES``); by default keep
        the recorded times, of which there may then be at most ``MAX_SAMPLES``.

    The spline is "not-a-knot" (exact for cubic motion); with two samples it is a straight
    line at constant speed.
    """
    t = np.array(times, dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise ValueError("times must be a 1-d array of finite numbers")
    p = np.array(poses, dtype=float)
    if p.shape != (t.size, 6) or not np.all(np.isfinite(p)):
        raise ValueError(f"poses must be finite with shape ({t.size}, 6), got {np.shape(poses)}")
    step = np.diff(t)
    back = np.flatnonzero(step < 0)
    if back.size:
        i = back[0] + 1
        raise ValueError(
            f"times must not decrease: sample {i} at {float(t[i])} s follows {float(t[i - 1])} s"
        )
    same = step == 0
    jump = np.flatnonzero(same & np.any(p[1:] != p[:-1], axis=1))
    if jump.size:
        i = jump[0] + 1
        raise ValueError(
            f"samples {i - 1} and {i} hold different poses at the same time {float(t[i])} s"
        )
    keep = np.concatenate([[True], ~same])
    t, p = t[keep], p[keep]
    if t.size < 2:
        raise ValueError("a recorded trajectory needs at least 2 distinct times")
    if samples is None and t.size > MAX_SAMPLES:
        raise ValueError(
            f"a recorded trajectory of {t.size:,} samples is longer than the {MAX_SAMPLES:,} "
            "a trajectory may hold: resample it on fewer"
        )
    p[:, 3:] = np.unwrap(p[:, 3:], axis=0)
    # Imported here: scipy.interpolate (and scipy.optimize, which it loads) would add about
    # 0.4 s to every command line, and only a recorded trajectory is fitted with it.
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(t, p, axis=0)
    if samples is not None:
        t = _times(t[-1] - t[0], samples) + t[0]
    return Trajectory(t, spline(t), spline(t, 1), spline(t, 2))


def hermite(times, values, rates, at) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite interpolation of samples with their time derivatives.

    Parameters
    ----------
    times : array (M,)
        Strictly increasing sample times (s), M >= 2.
    values, rates : arrays (M, K)
        Samples and their derivatives (per second), e.g. poses and pose rates.
    at : array (T,)
        Times to interpolate at; outside ``times`` the end segments are extended.

    Returns
    -------
    values, rates : arrays (T, K)
        Exact for cubics; the error of smooth motions falls as the fourth power of the
        sample spacing (the rates' as the third).
    """
    t_ref = np.asarray(times, dtype=float)
    t = np.asarray(at, dtype=float)
    j = np.clip(np.searchsorted(t_ref, t, side="right") - 1, 0, t_ref.size - 2)
    h = (t_ref[j + 1] - t_ref[j])[:, None]
    s = ((t - t_ref[j]) / h[:, 0])[:, None]
    s2, s3 = s * s, s * s * s
    p0, p1, m0, m1 = values[j], values[j + 1], rates[j] * h, rates[j + 1] * h
    value = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (3 * s2 - 2 * s3) * p1
    value += (s3 - s2) * m1
    rate = (6 * s2 - 6 * s) * (p0 - p1) + (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1
    return value, rate / h
