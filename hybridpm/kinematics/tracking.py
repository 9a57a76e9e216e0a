"""Path-tracking forward kinematics (the thesis's "numerical integration" route, section 4.2).

An actuator path is followed from a known pose in small steps, so that the platform stays
on the assembly mode it started in: each step predicts the pose from the forward Jacobian
(twist = J qdot) and corrects it with the batched Newton solver of :mod:`hybridpm.forward`.
A step is at most :data:`MAX_MOTION` long, and is halved when the corrector needs many
iterations, fails, or corrects the prediction by more than a fraction of its motion.  Along the way the tracker watches

- the sign of det J_x and of the motor entries of J_q, which change when the path crosses
  a singularity of the first or second kind (thesis naming, see :mod:`hybridpm.jacobian`),
- the singularity class at a safety ``margin``, which catches the path meeting one,
- the joint and actuator limits of :func:`hybridpm.kinematics.reachability`,

and stops at the first event, located by bisection to within ``locate_tol`` of a path
segment.  Between samples the actuator path is taken as a straight line (motor angles
along the shorter way round).

One module of about 600 lines: the predictor, the corrector, the event tests and their
location by bisection are one algorithm sharing the tracker's state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.design import Design
from ..model.legs import ACTUATOR_NAMES
from ..model.pose import as_batch, pose_distance, wrap_angle
from .forward import _validate_actuators, forward_kinematics
from .inverse import Reachability, inverse_kinematics, reachability
from .jacobian import (
    SINGULARITY_CLASSES,
    SINGULARITY_TOL,
    conditioning_from,
    constraint_jacobians,
    pose_rate_from_twist,
    singularity,
    singularity_codes,
)

#: Kinds of event that stop the tracking ("none" when the whole path is followed).
EVENTS = ("none", "first kind", "second kind", "combined", "limits", "no convergence")
#: Default safety margin: poses with a singularity class at this relative tolerance (see
#: :func:`hybridpm.jacobian.singularity`) count as meeting the singularity.
SINGULARITY_MARGIN = 1e-3
#: Default precision of an event's location, as a fraction of one path segment.
LOCATE_TOL = 1e-4
#: Default precision of an event's location in :func:`live_step`.
LIVE_LOCATE_TOL = 1e-2
#: Largest predicted platform motion in one step, in characteristic lengths (rotations
#: weighted by the characteristic length).
MAX_MOTION = 0.05
#: Corrector iterations allowed before a step is halved.
CORRECTOR_ITERATIONS = 5
#: Largest correction, relative to the predicted motion, before a step is halved.
JUMP_RATIO = 0.25
#: Allowed mismatch between ``start_pose`` and the first actuator sample (radians for the
#: motors, characteristic lengths for the pistons).
START_TOL = 1e-6
# Corrections below this (characteristic lengths) are round-off, whatever the prediction.
_JUMP_FLOOR = 1e-9
# Mismatch of the start below which polishing it with Newton is pointless.
_POLISHED = 1e-12


@dataclass(frozen=True)
class TrackResult:
    """A tracked actuator path.

    Attributes
    ----------
    poses : array (M, 6)
        Pose at every sample; NaN from ``event_index`` on.
    ok : array (M,) of bool
        True at the samples reached within the limits and away from singularities.
    conditioning : array (M,)
        Inverse condition number of the homogeneous Jacobian
        (:func:`hybridpm.jacobian.conditioning`) at every sample; NaN from ``event_index`` on.
    event : str
        One of :data:`EVENTS`: "none", a singularity class ("first kind", "second kind",
        "combined"), "limits" or "no convergence".
    event_index : int or None
        First sample not reached (0 when the start itself is rejected), None without event.
    event_position : float
        Path parameter (in samples, ``event_index - 1 <= event_position < event_index``)
        of the last good point, within ``locate_tol`` of the event; NaN without event.
    reason : str
        What happened, completing "the path ..." (e.g. "leaves the limits: Piston 1:
        3000.02 is above the maximum 3000.00"); "" without event.
    message : str
        Readable account of the event with its place ("" without event).
    last_pose : array (6,)
        The last good pose: at ``event_position``, or the end of the path without event.
    last_actuators : array (6,)
        The actuator values at ``last_pose``.
    steps : int
        Predictor-corrector steps accepted.
    """

    poses: np.ndarray
    ok: np.ndarray
    conditioning: np.ndarray
    event: str
    event_index: int | None
    event_position: float
    reason: str
    message: str
    last_pose: np.ndarray
    last_actuators: np.ndarray
    steps: int

    @property
    def reached(self) -> bool:
        """True when the whole path was followed."""
        return self.event == "none"


@dataclass(frozen=True, eq=False)
class KnownPose:
    """A pose with what is known of it, handed from one live step to the next so that
    nothing is computed twice.

    Attributes
    ----------
    pose, actuators : arrays (6,)
        The pose and its actuator values.
    jx, jq : arrays (6, 6) and (6,)
        The constraint Jacobians there (:func:`hybridpm.constraint_jacobians`).
    reach : Reachability or None
        Its limits (:func:`hybridpm.reachability`), None where they were not checked.
    det_sign, margin : float or None
        The sign of det J_x and the singularity margin the pose passed (the tracker's
        checks of a pose it reached), None where not checked: a live step from the pose
        then does not check it again.
    inverse_condition : float or None
        Its inverse condition number (:func:`hybridpm.conditioning`), None where not known.
    """

    pose: np.ndarray
    actuators: np.ndarray
    jx: np.ndarray
    jq: np.ndarray
    reach: Reachability | None
    det_sign: float | None = None
    margin: float | None = None
    inverse_condition: float | None = None

    def passed(self, margin: float) -> bool:
        """True when the pose was found free of every singularity class at ``margin`` or a
        wider one: the classes only shrink as the margin does."""
        return self.margin is not None and self.margin >= margin


@dataclass(frozen=True)
class LiveStep:
    """Outcome of one live actuator step (see :func:`live_step`).

    Attributes
    ----------
    ok : bool
        True when the target actuators were reached.
    pose : array (6,)
        The pose to show: the new pose when ``ok``, else the start pose, unchanged.
    actuators : array (6,)
        The actuator values of ``pose`` (the target, or the start values).
    message : str
        Why the target was not reached ("" when ``ok``), with where on the way.
    reason : str
        The same without the place: what the move does ("leaves the limits: ...").
    event : str
        One of :data:`EVENTS`.
    conditioning : float
        Inverse condition number at ``pose`` (NaN if the start itself was rejected).
    reached_pose, reached_actuators : array (6,)
        The farthest good point on the way to the target (the target when ``ok``).
    known : KnownPose
        ``pose`` with its actuators, Jacobians and limits (for the next step).
    """

    ok: bool
    pose: np.ndarray
    actuators: np.ndarray
    message: str
    reason: str
    event: str
    conditioning: float
    reached_pose: np.ndarray
    reached_actuators: np.ndarray
    known: KnownPose


@dataclass(frozen=True)
class _State:
    """A good point of the path: pose, actuators, the constraint Jacobians there and its
    limits (None where not checked)."""

    pose: np.ndarray
    actuators: np.ndarray
    jx: np.ndarray
    jq: np.ndarray
    det_sign: float
    reach: Reachability | None = None


@dataclass(frozen=True)
class _Failure:
    """Why a trial point was rejected; ``bracket`` failures are located by bisection.

    ``text`` completes the sentence "the path ...", ``detail`` says why.
    """

    event: str
    text: str
    detail: str
    bracket: bool


def track_forward_kinematics(
    design: Design,
    actuator_path,
    start_pose,
    *,
    margin: float = SINGULARITY_MARGIN,
    limits: bool = True,
    locate_tol: float = LOCATE_TOL,
) -> TrackResult:
    """Follow an actuator path from a known pose, staying on its assembly mode.

    Parameters
    ----------
    design : Design
    actuator_path : array (M, 6)
        Motors 1..3 (radians) and pistons 1..3 (length) at M >= 1 samples.
    start_pose : array (6,)
        Pose (x, y, z, roll, pitch, yaw) at the first sample; its inverse kinematics must
        match ``actuator_path[0]`` within :data:`START_TOL`.
    margin : float
        Relative tolerance of the singularity test (in [1e-6, 1)): poses whose class at
        this tolerance is not "none" stop the tracking.
    limits : bool
        Stop where the path leaves the actuator or joint limits.
    locate_tol : float
        Precision of an event's location, as a fraction of a path segment (in (0, 0.5]).

    Returns
    -------
    TrackResult

    Raises
    ------
    ValueError
        On a malformed path or start pose, or a start pose that does not match the path.
    """
    path, start = _checked(design, actuator_path, start_pose, margin, locate_tol)
    return _Tracker(design, margin, limits, locate_tol).run(path, start)[0]


def _checked(design: Design, actuator_path, start_pose, margin, locate_tol, check_start=True):
    """The validated path (M, 6) and start pose (6,), polished onto the path's start
    (unless ``check_start`` is False: a start known to be the pose of the path's start)."""
    path = _validate_path(design, actuator_path)
    _check_tolerance("margin", margin, SINGULARITY_TOL, 1.0, upper_open=True)
    _check_tolerance("locate_tol", locate_tol, 0.0, 0.5, lower_open=True)
    if not check_start:
        return path, _single(start_pose, "start_pose")
    return path, _validate_start(design, path[0], start_pose)


def live_step(
    design: Design,
    pose,
    target,
    *,
    actuators=None,
    known: KnownPose | None = None,
    margin: float = SINGULARITY_MARGIN,
    limits: bool = True,
    locate_tol: float = LIVE_LOCATE_TOL,
) -> LiveStep:
    """Move the actuators from the current pose to ``target``, as a slider does.

    Parameters
    ----------
    design : Design
    pose : array (6,)
        The current pose.
    target : array (6,)
        The new actuator values (motors in radians, pistons in length).
    actuators : array (6,), optional
        The current actuator values; by default the inverse kinematics of ``pose``.
    known : KnownPose, optional
        What the caller knows of ``pose`` (e.g. ``known`` of the step before): its
        Jacobians and limits are then not computed again, nor its checks, and its
        actuators are taken as those of the pose (not checked against its inverse
        kinematics).  Its pose and actuators must be ``pose`` and ``actuators``.
    margin, limits, locate_tol
        As in :func:`track_forward_kinematics`; an event is located only roughly by
        default, since the platform stays at the start pose anyway.

    Returns
    -------
    LiveStep
    """
    pose = _single(pose, "pose")
    current = inverse_kinematics(design, pose) if actuators is None else actuators
    current = _single(current, "actuators")
    target = _single(target, "target")
    if known is not None and not (
        np.array_equal(known.pose, pose) and np.array_equal(known.actuators, current)
    ):
        raise ValueError("known must be of the start pose and its actuators")
    path, start = _checked(
        design, np.stack([current, target]), pose, margin, locate_tol, known is None
    )
    if not np.array_equal(start, pose):
        known = None  # the start was polished: what is known is of another pose
    res, states = _Tracker(design, margin, limits, locate_tol).run(path, start, known)
    ok = res.reached
    shown = 1 if ok else 0
    state = states[shown] if len(states) > shown else None
    return LiveStep(
        ok=ok,
        pose=res.poses[1].copy() if ok else pose,
        actuators=target if ok else current,
        message=res.message,
        reason=res.reason,
        event=res.event,
        conditioning=float(res.conditioning[shown]),
        reached_pose=res.last_pose,
        reached_actuators=res.last_actuators,
        known=_known(design, state, res.conditioning[shown], margin, known, start, current),
    )


def _known(
    design: Design, state: _State | None, conditioning, margin, given, pose, actuators
) -> KnownPose:
    """The shown pose with what the tracker knows of it (its checks at ``margin``, its
    ``conditioning``), or ``given``, the caller's KnownPose of the start, for a start
    rejected at once; only a start rejected at once without one has its Jacobians
    computed here."""
    if state is not None:
        return KnownPose(
            state.pose, state.actuators, state.jx, state.jq, state.reach,
            state.det_sign, margin, float(conditioning),
        )  # fmt: skip
    if given is not None:
        return given
    jx, jq = constraint_jacobians(design, pose, actuators)
    return KnownPose(pose, actuators, jx, jq, None)


class _Tracker:
    """The predictor-corrector loop with its step control and event checks."""

    def __init__(self, design: Design, margin: float, limits: bool, locate_tol: float):
        self.design = design
        self.margin = margin
        self.limits = limits
        self.tol = locate_tol
        self.length = design.characteristic_length

    def run(self, path: np.ndarray, start: np.ndarray, known: KnownPose | None = None):
        """The tracked path (TrackResult) and the states of the samples reached (list)."""
        m = path.shape[0]
        poses = np.full((m, 6), np.nan)
        state, failure = self._assess(start, path[0], None, known)
        if failure is not None:
            return self._result(
                poses, 0, 0.0, _State(start, path[0], np.eye(6), np.ones(6), 0.0), failure, [], 0
            )
        poses[0] = start
        states = [state]
        steps = 0
        h = 1.0
        for i in range(m - 1):
            delta = path[i + 1] - path[i]
            delta[:3] = wrap_angle(delta[:3])
            f = 0.0  # fraction of segment i done
            bad = None  # fraction of the nearest rejected point, and why
            rate = None
            while f < 1.0:
                if rate is None:
                    rate, reach = self._rate(state, delta)
                target = min(f + h, f + reach, 1.0)
                confirm = bad is not None and bad[0] - f <= self.tol
                if confirm:
                    target = bad[0]
                elif bad is not None:
                    target = min(target, 0.5 * (f + bad[0]))
                q = path[i + 1] if target == 1.0 else path[i] + target * delta
                new, failure = self._trial(state, q, state.pose + (target - f) * rate)
                if new is not None:
                    state, steps, rate = new, steps + 1, None
                    h = min(2.0 * (target - f), 1.0)
                    f = target
                    if confirm:
                        bad = None  # the bracket came from a step too long: none here
                    continue
                if confirm:
                    event = failure if failure.bracket else bad[1]
                    return self._result(poses, i + 1, i + f, state, event, states, steps)
                if failure.bracket:
                    bad = (target, failure)
                elif target - f <= self.tol:
                    return self._result(poses, i + 1, i + f, state, failure, states, steps)
                else:
                    h = 0.5 * (target - f)
            poses[i + 1] = state.pose
            states.append(state)
        return self._result(poses, None, np.nan, state, None, states, steps)

    def _rate(self, state: _State, delta: np.ndarray) -> tuple[np.ndarray, float]:
        """Pose rate per unit fraction of a segment changing the actuators by ``delta``,
        and the fraction that moves the platform by :data:`MAX_MOTION`.

        J_x is regular here: every accepted state passed the singularity margin.
        """
        # forward_velocity, from the Jacobians already at hand: J_x twist = J_q qdot.
        twist = np.linalg.solve(state.jx, state.jq * delta)
        speed = np.linalg.norm(twist[:3]) + self.length * np.linalg.norm(twist[3:])
        reach = MAX_MOTION * self.length / speed if speed > 0 else np.inf
        return pose_rate_from_twist(state.pose, twist), reach

    def _trial(self, state: _State, q: np.ndarray, predicted: np.ndarray):
        """Correct the predicted pose for actuators ``q``: (new state, None) or (None, why)."""
        res = forward_kinematics(self.design, q, predicted, max_iterations=CORRECTOR_ITERATIONS)
        status = res.status
        if status == "wrong branch":
            # A motor anchor crossed to the other side of its radial axis: the motor
            # entry of J_q changed sign, most likely the one that was smallest.
            name = ACTUATOR_NAMES[int(np.argmin(state.jq[:3]))]
            return None, _crossed("second kind", f"the leg of {name} passes its radial axis")
        if status == "singular":
            # Newton does not return a singular solution; the prediction is close to it.
            return None, _met(self._nearest_class(predicted), "the corrector lands on it")
        if status != "converged":
            return None, _stuck(f"the corrector ends {status}")
        pose = res.pose
        # How far the prediction moved, and how far the corrector moved it.
        moved, corrected = pose_distance(
            np.stack([predicted, pose]), np.stack([state.pose, predicted]), self.length
        )
        if corrected > JUMP_RATIO * moved + _JUMP_FLOOR * self.length:
            return None, _stuck("the corrector jumps away from the prediction")
        return self._assess(pose, q, state)

    def _assess(self, pose, q, previous: _State | None, known: KnownPose | None = None):
        """Check a solved pose against the previous state, the margin and the limits;
        ``known``: its Jacobians and limits when the caller has them."""
        if known is None:
            jx, jq = constraint_jacobians(self.design, pose, q)
        else:
            jx, jq = known.jx, known.jq
        passed = known is not None and known.passed(self.margin)
        if passed:
            det_sign = known.det_sign
        else:
            det_sign = float(np.sign(np.linalg.det(jx)))
        if previous is not None and det_sign != previous.det_sign:
            return None, _crossed("first kind", "det J_x changes sign")
        flipped = np.flatnonzero(jq[:3] <= 0)
        if flipped.size:
            names = ", ".join(ACTUATOR_NAMES[k] for k in flipped)
            return None, _crossed("second kind", f"the leg of {names} passes its radial axis")
        if not passed:
            code = singularity_codes(jx[None], jq[None, :3], self.length, self.margin)[0]
            cls = SINGULARITY_CLASSES[code]
            if cls != "none":
                return None, _met(cls, f"closer than the margin {self.margin:g}")
        reach = None if known is None else known.reach
        if self.limits:
            reach = reachability(self.design, pose) if reach is None else reach
            if not reach.ok[0]:
                reasons = "; ".join(reach.reasons(0))
                return None, _Failure("limits", "leaves the limits", reasons, True)
        return _State(pose, q, jx, jq, det_sign, reach), None

    def _nearest_class(self, pose: np.ndarray) -> str:
        """Class of the singularity nearest to a pose: the first shown as the tolerance grows."""
        for tol in np.logspace(np.log10(self.margin), 0.0, 13):
            cls = singularity(self.design, pose, tol)
            if cls != "none":
                break
        return cls

    def _result(self, poses, index, position, state, failure, states, steps):
        ok = np.zeros(poses.shape[0], dtype=bool)
        reached = poses.shape[0] if index is None else index
        ok[:reached] = True
        reason = "" if failure is None else f"{failure.text}: {failure.detail}"
        cond = np.full(poses.shape[0], np.nan)
        if reached:
            jx, jq = np.stack([s.jx for s in states]), np.stack([s.jq for s in states])
            cond[:reached] = conditioning_from(jx, jq, self.length)[0]
        if failure is not None and failure.event == "no convergence":
            # Near a fold of the first kind Newton fails before the margin is met.
            inv_cond = float(conditioning_from(state.jx, state.jq, self.length)[0])
            reason += f" (inverse condition number {inv_cond:.2g} at the last good pose)"
        return TrackResult(
            poses=poses,
            ok=ok,
            conditioning=cond,
            event="none" if failure is None else failure.event,
            event_index=index,
            event_position=float(position),
            reason=reason,
            message="" if failure is None else f"{_place(index, position)} the path {reason}",
            last_pose=state.pose.copy(),
            last_actuators=state.actuators.copy(),
            steps=steps,
        ), states


def _place(index: int, position: float) -> str:
    if index == 0:
        return "At the start pose"
    return f"Between samples {index - 1} and {index} (at {position:.4f})"


def _crossed(kind: str, detail: str) -> _Failure:
    return _Failure(kind, f"crosses a singularity of the {kind}", detail, True)


def _met(kind: str, detail: str) -> _Failure:
    text = f"meets a singularity of the {kind}"
    if kind == "combined":
        text = "meets a combined singularity (first and second kind)"
    return _Failure(kind, text, detail, True)


def _stuck(detail: str) -> _Failure:
    return _Failure("no convergence", "cannot be followed", detail, False)


def _validate_path(design: Design, actuator_path) -> np.ndarray:
    arr = np.asarray(actuator_path, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 6 or arr.shape[0] == 0:
        raise ValueError(
            f"actuator_path must have shape (M, 6) with M >= 1, got {np.shape(actuator_path)}"
        )
    path, _ = _validate_actuators(design, arr)
    return path.copy()


def _validate_start(design: Design, first: np.ndarray, start_pose) -> np.ndarray:
    start = _single(start_pose, "start_pose")
    if not np.all(np.isfinite(start)):
        raise ValueError("start_pose must be finite")
    back = inverse_kinematics(design, start)
    motor = np.abs(wrap_angle(back[:3] - first[:3]))
    piston = np.abs(back[3:] - first[3:]) / design.characteristic_length
    err = max(float(np.max(motor)), float(np.max(piston)))
    if not err <= START_TOL:
        worst = int(np.argmax(np.concatenate([motor, piston])))
        raise ValueError(
            "start_pose does not match actuator_path[0]: its inverse kinematics differs "
            f"in {ACTUATOR_NAMES[worst]} by {err:.3g} (tolerance {START_TOL:g})"
        )
    if err <= _POLISHED:
        return start
    res = forward_kinematics(design, first, start, max_iterations=CORRECTOR_ITERATIONS)
    # A start that cannot be polished is judged as it is, by the tracker's own checks.
    return res.pose if res.converged else start


def _single(values, name: str) -> np.ndarray:
    arr, single = as_batch(values, 6, name)
    if not single:
        raise ValueError(f"{name} must have shape (6,), got {np.shape(values)}")
    return arr[0]


def _check_tolerance(
    name: str,
    value: float,
    low: float,
    high: float,
    *,
    lower_open: bool = False,
    upper_open: bool = False,
) -> None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    ok = np.isfinite(v) and (v > low if lower_open else v >= low)
    if not (ok and (v < high if upper_open else v <= high)):
        lo, hi = "(" if lower_open else "[", ")" if upper_open else "]"
        raise ValueError(f"{name} must lie in {lo}{low:g}, {high:g}{hi}, got {value!r}")
