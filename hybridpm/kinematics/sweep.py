"""Actuator sweeps (thesis sections 4.2.1 to 4.2.5): move some actuators, hold the others.

Each sweep is solved twice, by path tracking (:mod:`hybridpm.tracking`) and by the Newton
forward kinematics of :mod:`hybridpm.forward` started from the previous Newton solution,
so that the two routes check each other as the thesis's optimisation and numerical
integration did.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.design import Design
from ..model.legs import ACTUATOR_NAMES
from ..model.pose import rotation_angle
from .forward import forward_kinematics
from .inverse import inverse_kinematics
from .tracking import SINGULARITY_MARGIN, _single, track_forward_kinematics

#: The actuator sets of the thesis's sweeps, sections 4.2.1 to 4.2.5.
THESIS_SWEEPS = {
    "Motor 1": (0,),
    "Motors 1 and 2": (0, 1),
    "Piston 1": (3,),
    "Pistons 1 and 2": (3, 4),
    "All actuators": (0, 1, 2, 3, 4, 5),
}


@dataclass(frozen=True)
class SweepResult:
    """A sweep solved by path tracking and by the Newton forward kinematics.

    Attributes
    ----------
    actuators : tuple of int
        Indices (0..5, motors then pistons) of the swept actuators.
    inputs : array (steps, k)
        Values of the k swept actuators (radians or length) at every sample.
    actuator_path : array (steps, 6)
        All six actuator values at every sample.
    tracked : array (steps, 6)
        Poses by path tracking from the start pose; NaN from the tracking event on.
    newton : array (steps, 6)
        Poses by Newton, each started from the previous Newton solution; NaN where it
        did not converge.
    newton_status : array (steps,) of str
        Status of every Newton solve (see :class:`hybridpm.forward.FKResult`).
    position_error, orientation_error : array (steps,)
        Distance between the two platform positions (length) and angle between the two
        orientations (radians); NaN where either route has no pose.
    event, message : str
        The tracking event and its account (see :class:`hybridpm.tracking.TrackResult`).
    event_index : int or None
        First sample the tracking did not reach.
    conditioning : array (steps,)
        Inverse condition number along the tracked sweep.
    """

    actuators: tuple
    inputs: np.ndarray
    actuator_path: np.ndarray
    tracked: np.ndarray
    newton: np.ndarray
    newton_status: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    event: str
    message: str
    event_index: int | None
    conditioning: np.ndarray

    @property
    def max_position_error(self) -> float:
        """Largest position disagreement (length), NaN if no sample has both poses."""
        return _nanmax(self.position_error)

    @property
    def max_orientation_error(self) -> float:
        """Largest orientation disagreement (radians), NaN if no sample has both poses."""
        return _nanmax(self.orientation_error)


def sweep(
    design: Design,
    start_pose,
    actuators,
    ranges,
    steps: int = 101,
    *,
    margin: float = SINGULARITY_MARGIN,
    limits: bool = True,
) -> SweepResult:
    """Move some actuators together from a pose, holding the others, by two routes.

    Parameters
    ----------
    design : Design
    start_pose : array (6,)
        The pose the sweep starts from; the held actuators keep its values.
    actuators : sequence of int or str
        The swept actuators, as indices 0..5 (motors 1..3, pistons 1..3) or names from
        :data:`hybridpm.design.ACTUATOR_NAMES`; e.g. the values of :data:`THESIS_SWEEPS`.
    ranges : array (2,) or (k, 2)
        First and last value of every swept actuator (radians or length); one pair is
        used for all.  The samples are equally spaced, so actuators with equal ranges move
        at equal rates, as in the thesis.  The tracking first moves along a straight line
        from the start pose's actuator values to the first sample.
    steps : int
        Number of samples, at least 2.
    margin, limits
        As in :func:`hybridpm.tracking.track_forward_kinematics`.

    Returns
    -------
    SweepResult
    """
    chosen = _actuator_indices(actuators)
    bounds = _ranges(ranges, len(chosen))
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 2:
        raise ValueError(f"steps must be an integer of at least 2, got {steps!r}")
    start = _single(start_pose, "start_pose")
    if not np.all(np.isfinite(start)):
        raise ValueError("start_pose must be finite")
    home = inverse_kinematics(design, start)
    inputs = np.linspace(bounds[:, 0], bounds[:, 1], int(steps))
    path = np.tile(home, (int(steps), 1))
    path[:, list(chosen)] = inputs
    track = track_forward_kinematics(
        design, np.vstack([home, path]), start, margin=margin, limits=limits
    )
    newton, status = _newton_chain(design, path, start)
    tracked = track.poses[1:]
    both = np.all(np.isfinite(tracked), axis=1) & np.all(np.isfinite(newton), axis=1)
    position = np.full(int(steps), np.nan)
    orientation = np.full(int(steps), np.nan)
    if both.any():
        position[both] = np.linalg.norm(tracked[both, :3] - newton[both, :3], axis=1)
        orientation[both] = rotation_angle(tracked[both], newton[both])
    return SweepResult(
        actuators=chosen,
        inputs=inputs,
        actuator_path=path,
        tracked=tracked,
        newton=newton,
        newton_status=status,
        position_error=position,
        orientation_error=orientation,
        event=track.event,
        message=_message(track, chosen),
        event_index=None if track.event_index is None else max(track.event_index - 1, 0),
        conditioning=track.conditioning[1:],
    )


def _newton_chain(design: Design, path: np.ndarray, start: np.ndarray):
    """Newton at every sample, started from the last converged solution."""
    poses = np.full(path.shape, np.nan)
    status = np.empty(path.shape[0], dtype="<U13")
    guess = start
    for i, q in enumerate(path):
        res = forward_kinematics(design, q, guess)
        status[i] = res.status
        if res.converged:
            poses[i] = guess = res.pose
    return poses, status


def _message(track, chosen: tuple) -> str:
    """The tracking event told in the sweep's terms: where, by the swept input values."""
    if track.event == "none":
        return ""
    if track.event_index == 0:
        place = "At the start pose"
    elif track.event_index == 1:
        place = "On the way from the start pose to the first sample"
    else:
        values = ", ".join(_value(k, track.last_actuators[k]) for k in chosen)
        place = f"After sample {track.event_index - 2} (at {values})"
    return f"{place} the sweep {track.reason}"


def _value(k: int, value: float) -> str:
    if k < 3:
        return f"{ACTUATOR_NAMES[k]} = {np.degrees(value):.2f} deg"
    return f"{ACTUATOR_NAMES[k]} = {value:.2f}"


def _nanmax(values: np.ndarray) -> float:
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else float("nan")


def _actuator_indices(actuators) -> tuple:
    if isinstance(actuators, (str, int, np.integer)):
        actuators = [actuators]
    try:
        items = list(actuators)
    except TypeError:
        raise ValueError(
            f"actuators must be a sequence of indices or names, got {actuators!r}"
        ) from None
    if not items:
        raise ValueError("actuators must name at least one actuator")
    out = []
    for item in items:
        if isinstance(item, str):
            if item not in ACTUATOR_NAMES:
                raise ValueError(f"unknown actuator {item!r}; expected one of {ACTUATOR_NAMES}")
            out.append(ACTUATOR_NAMES.index(item))
        elif isinstance(item, (int, np.integer)) and not isinstance(item, bool) and 0 <= item < 6:
            out.append(int(item))
        else:
            raise ValueError(f"actuator index must be an integer 0..5, got {item!r}")
    if len(set(out)) != len(out):
        raise ValueError(f"actuators are repeated: {items!r}")
    return tuple(out)


def _ranges(ranges, k: int) -> np.ndarray:
    try:
        arr = np.asarray(ranges, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"ranges must be numbers, got {ranges!r}") from None
    if arr.shape == (2,):
        arr = np.tile(arr, (k, 1))
    if arr.shape != (k, 2):
        raise ValueError(
            f"ranges must have shape (2,) or ({k}, 2) for {k} actuators, got {np.shape(ranges)}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError("ranges must be finite")
    return arr
