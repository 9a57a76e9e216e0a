"""Actuator limits and where a trajectory exceeds them.

Limits are magnitudes in SI units: motor torque (N m) and speed (rad/s), piston force (N)
and speed (m/s); infinite means unlimited.  :func:`check_actuators` reports every interval
of consecutive samples where |value| is above its limit, with its peak.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.legs import ACTUATOR_NAMES
from .inverse import DynamicsResult


def _limit(name: str, value) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape not in ((), (3,)):
        raise ValueError(f"{name} must be one number or three, got {value!r}")
    arr = np.broadcast_to(arr, (3,)).copy()
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise ValueError(f"{name} must be positive (inf for none), got {value!r}")
    return arr


@dataclass(frozen=True)
class ActuatorLimits:
    """Largest allowed magnitudes; each a number or three numbers (one per actuator).

    Parameters
    ----------
    torque : motor torque, N m.
    force : piston force, N.
    motor_speed : motor speed, rad/s.
    piston_speed : piston speed, m/s.
    """

    torque: float | np.ndarray = np.inf
    force: float | np.ndarray = np.inf
    motor_speed: float | np.ndarray = np.inf
    piston_speed: float | np.ndarray = np.inf

    def __post_init__(self) -> None:
        for name in ("torque", "force", "motor_speed", "piston_speed"):
            object.__setattr__(self, name, _limit(name, getattr(self, name)))


@dataclass(frozen=True)
class Exceedance:
    """One interval where an actuator exceeds a limit.

    Attributes
    ----------
    actuator : str
        "Motor 1" ... "Piston 3".
    quantity : str
        "torque", "force" or "speed".
    start, end : float
        Times (s) of the first and last samples above the limit.
    peak_time : float
        Time (s) of the largest magnitude in the interval.
    peak : float
        The value there (signed, SI).
    limit : float
        The limit it exceeds.
    unit : str
        Unit of ``peak`` and ``limit``.
    """

    actuator: str
    quantity: str
    start: float
    end: float
    peak_time: float
    peak: float
    limit: float
    unit: str

    def __str__(self) -> str:
        return (
            f"{self.actuator} {self.quantity} {self.peak:.6g} {self.unit} exceeds the limit "
            f"{self.limit:.6g} {self.unit} from t = {self.start:.6g} s to {self.end:.6g} s "
            f"(peak at {self.peak_time:.6g} s)"
        )

    def as_dict(self) -> dict:
        """Plain values for JSON."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


def check_actuators(result: DynamicsResult, limits: ActuatorLimits) -> list[Exceedance]:
    """Intervals of ``result`` where an effort or speed is above ``limits``, by actuator."""
    if not isinstance(limits, ActuatorLimits):
        raise ValueError(f"limits must be ActuatorLimits, got {type(limits).__name__}")
    series = [
        (0, "torque", "N m", result.efforts[:, :3], limits.torque),
        (3, "force", "N", result.efforts[:, 3:], limits.force),
        (0, "speed", "rad/s", result.rates[:, :3], limits.motor_speed),
        (3, "speed", "m/s", result.rates[:, 3:], limits.piston_speed),
    ]
    found = []
    for first, quantity, unit, values, limit in series:
        over = np.abs(values) > limit
        for k in np.flatnonzero(over.any(axis=0)):
            for start, stop in mask_runs(over[:, k]):
                peak = start + int(np.argmax(np.abs(values[start:stop, k])))
                found.append(
                    Exceedance(
                        actuator=ACTUATOR_NAMES[first + k],
                        quantity=quantity,
                        start=float(result.times[start]),
                        end=float(result.times[stop - 1]),
                        peak_time=float(result.times[peak]),
                        peak=float(values[peak, k]),
                        limit=float(limit[k]),
                        unit=unit,
                    )
                )
    order = {name: i for i, name in enumerate(ACTUATOR_NAMES)}
    return sorted(found, key=lambda e: (order[e.actuator], e.quantity, e.start))


def mask_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, stop) index pairs of the runs of True in a 1-d mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))
