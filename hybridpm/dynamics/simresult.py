"""What a simulation (:mod:`.simulate`) records: its time series and its events.

:class:`Recorder` takes the sensor rows MuJoCo gives at every recorded step and turns them,
chunk by chunk, into the series of a :class:`SimulationResult`: the platform pose from the
body's frame sensors, the actuators, the efforts, the tracking errors against the commanded
pose and the widest spherical-joint gap.  Singularities and limits are checked on the
simulated poses every ``stride`` samples (they change slowly and cost more to check).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..kinematics.inverse import reachability
from ..kinematics.jacobian import conditioning
from ..model.design import Design
from ..model.pose import euler_from_matrix, rotation_angle
from .actuator_limits import ActuatorLimits, check_actuators, mask_runs
from .inverse import DynamicsResult
from .mjcf import MjcfModel
from .mjcf_writer import ACTUATORS

#: Inverse condition number below which a pose counts as near a singularity by default.
NEAR_SINGULAR = 1e-3
#: A spherical-joint gap above this fraction of the outer platform radius is reported.
GAP_TOLERANCE = 1e-4


@dataclass(frozen=True)
class Event:
    """Something that happened during a simulation.

    Attributes
    ----------
    kind : str
        ``"saturation"``, ``"singularity"``, ``"limit"``, ``"constraint"``, ``"diverged"``
        or ``"warning"`` (another warning of MuJoCo's).
    subject : str
        What it concerns: an actuator (``"Motor 2"``), a limit (``"Leg 3 U-joint"``), the
        ``"platform"``, the ``"spherical joints"`` or the ``"simulation"``.
    start, end : float
        Times (s) of the first and last samples where it holds.
    message : str
        One readable line.
    """

    kind: str
    subject: str
    start: float
    end: float
    message: str

    def as_dict(self) -> dict:
        """Plain values for JSON."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


@dataclass(frozen=True)
class SimulationResult:
    """Time series of a simulation, one sample per control step.

    Attributes
    ----------
    times : array (N,)
        s.
    commanded, poses : arrays (N, 6)
        Commanded and simulated platform poses (design unit, radians).
    commanded_actuators, actuators : arrays (N, 6)
        Commanded and simulated actuator readings (radians, design unit).
    actuator_rates : array (N, 6)
        Simulated actuator rates (rad/s, design unit/s).
    efforts, requested : arrays (N, 6)
        Applied efforts and what the controller asked for before the limits (N m, N).
    position_error, orientation_error : arrays (N,)
        Distance between the simulated and commanded platform origins (design unit) and
        the angle of the rotation between their orientations (radians).
    constraint_gap : array (N,)
        Widest opening of a spherical joint (design unit): MuJoCo's equalities are soft.
    events : tuple of Event
        In the order of their start.
    controller : str
    wall_time : float
        Wall-clock seconds spent simulating.
    complete : bool
        False when the simulation was stopped early or diverged.
    """

    times: np.ndarray
    commanded: np.ndarray
    poses: np.ndarray
    commanded_actuators: np.ndarray
    actuators: np.ndarray
    actuator_rates: np.ndarray
    efforts: np.ndarray
    requested: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    constraint_gap: np.ndarray
    events: tuple
    controller: str
    wall_time: float
    complete: bool

    def __len__(self) -> int:
        return self.times.size

    @property
    def duration(self) -> float:
        """Simulated seconds."""
        return float(self.times[-1] - self.times[0]) if self.times.size else 0.0

    @property
    def realtime_factor(self) -> float:
        """Simulated seconds per wall-clock second (inf before any wall time is spent)."""
        return self.duration / self.wall_time if self.wall_time > 0 else math.inf

    @property
    def max_position_error(self) -> float:
        """Largest position error (design unit)."""
        return float(np.max(self.position_error, initial=0.0))

    @property
    def max_orientation_error(self) -> float:
        """Largest orientation error (radians)."""
        return float(np.max(self.orientation_error, initial=0.0))

    @property
    def peak_efforts(self) -> np.ndarray:
        """Largest |applied effort| of each actuator (6,), N m and N."""
        return np.max(np.abs(self.efforts), axis=0, initial=0.0)

    @property
    def saturated(self) -> bool:
        """True when some actuator hit its effort limit."""
        return any(e.kind == "saturation" for e in self.events)

    def index(self, t: float) -> int:
        """Index of the last sample at or before time ``t`` (s), clipped to the series."""
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        return min(max(i, 0), self.times.size - 1)

    def pose_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(simulated, commanded) platform poses (6,) at time ``t`` (s), for playback."""
        i = self.index(t)
        return self.poses[i], self.commanded[i]


class Recorder:
    """Preallocated series of one simulation of ``n`` samples, filled chunk by chunk from
    MuJoCo's sensor rows (kept only for their chunk).

    ``gains`` (kp, kd) are the actuators' built-in feedback (SI, (6,) each), from which
    the requested efforts follow: ctrl - kp q - kd qdot.  Poses whose inverse condition
    number is below ``near_singular`` are reported as near a singularity.
    """

    def __init__(
        self, n: int, design: Design, model: MjcfModel, gains, stride: int, near_singular: float
    ):
        self.design, self.scale, self.stride = design, model.scale, stride
        self.near_singular = near_singular
        self.gains, self.limits = gains, model.effort_limits
        self.ctrl = np.zeros((n, model.model.nu))
        for name in ("commanded", "poses", "commanded_actuators", "actuators", "rates"):
            setattr(self, name, np.zeros((n, 6)))
        self.efforts, self.requested = np.zeros((n, 6)), np.zeros((n, 6))
        self.position_error, self.orientation_error, self.gap = (
            np.zeros(n),
            np.zeros(n),
            np.zeros(n),
        )
        self._to_unit = np.array([1.0] * 3 + [1.0 / model.scale] * 3)
        self._slices = {
            kind: np.r_[tuple(model.sensor(f"{a}_{kind}") for a in ACTUATORS)]
            for kind in ("pos", "vel", "force")
        }
        self._slices["position"] = np.r_[model.sensor("platform_pos")]
        self._slices["axes"] = np.r_[tuple(model.sensor(f"platform_{c}axis") for c in "xyz")]
        self._slices["gaps"] = np.r_[tuple(model.sensor(f"leg{v}_gap") for v in range(1, 7))]
        #: Sensor columns of the six gap vectors (rod end relative to anchor, m).
        self.gap_columns = self._slices["gaps"]
        self._checks: list[tuple[np.ndarray, np.ndarray, dict]] = []

    def finish(
        self, a: int, b: int, rows: np.ndarray, q_cmd: np.ndarray, pose_cmd: np.ndarray
    ) -> None:
        """Derive the series of samples a..b-1 from their sensor ``rows`` and the commanded
        actuators (SI) and poses."""
        if b <= a:
            return
        s, sl = slice(a, b), self._slices
        q, qd = rows[:, sl["pos"]], rows[:, sl["vel"]]
        self.actuators[s], self.rates[s] = q * self._to_unit, qd * self._to_unit
        self.efforts[s] = rows[:, sl["force"]]
        self.requested[s] = self.ctrl[s] - self.gains[0] * q - self.gains[1] * qd
        self.poses[s, :3] = rows[:, sl["position"]] / self.scale
        # The frame sensors give the axes of the body frame: the columns of its rotation.
        rotation = rows[:, sl["axes"]].reshape(-1, 3, 3).transpose(0, 2, 1)
        self.poses[s, 3:] = euler_from_matrix(rotation)
        self.commanded[s] = pose_cmd
        self.commanded_actuators[s] = q_cmd * self._to_unit
        self.position_error[s] = np.linalg.norm(self.poses[s, :3] - pose_cmd[:, :3], axis=1)
        self.orientation_error[s] = rotation_angle(self.poses[s], pose_cmd)
        gaps = rows[:, sl["gaps"]].reshape(-1, 6, 3)
        self.gap[s] = np.sqrt(np.max(np.sum(gaps**2, axis=2), axis=1)) / self.scale
        first = -(-a // self.stride) * self.stride
        picked = np.arange(first, b, self.stride)
        if picked.size:
            poses = self.poses[picked]
            inverse_condition = np.atleast_1d(conditioning(self.design, poses)[0])
            violations = reachability(self.design, poses).violations
            self._checks.append((picked, inverse_condition, violations))

    def events(
        self,
        times: np.ndarray,
        diverged: float | None,
        unstable: list[str] = (),
        warnings: list[tuple[float, str]] = (),
    ) -> list[Event]:
        """The events of the first ``len(times)`` samples, ordered by their start.

        ``diverged`` is when the simulation diverged (s), with MuJoCo's messages about it
        (``unstable``); ``warnings`` are MuJoCo's other warnings, with the time of the
        chunk they came in.
        """
        n = times.size
        out: list[Event] = []
        if n:
            out += _saturations(times, self.requested[:n], self.limits)
            out += self._checked_events(times)
            tol = GAP_TOLERANCE * self.design.platform_outer
            for start, stop in mask_runs(self.gap[:n] > tol):
                peak = float(np.max(self.gap[start:stop]))
                out.append(
                    Event(
                        "constraint",
                        "spherical joints",
                        float(times[start]),
                        float(times[stop - 1]),
                        f"a spherical joint opens by up to {peak:.3g} (design unit; "
                        f"tolerance {tol:.3g}) from t = {times[start]:.6g} s to "
                        f"{times[stop - 1]:.6g} s",
                    )
                )
        if diverged is not None:
            out.append(
                Event(
                    "diverged",
                    "simulation",
                    diverged,
                    diverged,
                    f"the simulation diverged at t = {diverged:.6g} s"
                    + "".join(f"; MuJoCo: {w}" for w in unstable[:1]),
                )
            )
        out += [Event("warning", "MuJoCo", t, t, f"MuJoCo: {m}") for t, m in warnings]
        return sorted(out, key=lambda e: (e.start, e.kind, e.subject))

    def _checked_events(self, times: np.ndarray) -> list[Event]:
        if not self._checks:
            return []
        picked = np.concatenate([c[0] for c in self._checks])
        keep = picked < times.size
        picked = picked[keep]
        inverse_condition = np.concatenate([c[1] for c in self._checks])[keep]
        # A check holds until the next one.
        ends = np.append(picked[1:] - 1, times.size - 1)
        out = []
        for start, stop in mask_runs(inverse_condition < self.near_singular):
            worst = float(np.min(inverse_condition[start:stop]))
            out.append(
                Event(
                    "singularity",
                    "platform",
                    float(times[picked[start]]),
                    float(times[ends[stop - 1]]),
                    f"near a singularity from t = {times[picked[start]]:.6g} s to "
                    f"{times[ends[stop - 1]]:.6g} s (inverse condition number down to {worst:.3g})",
                )
            )
        for name in sorted({name for c in self._checks for name in c[2]}):
            mask = np.concatenate(
                [c[2].get(name, np.zeros(c[0].size, dtype=bool)) for c in self._checks]
            )[keep]
            for start, stop in mask_runs(mask):
                out.append(
                    Event(
                        "limit",
                        name,
                        float(times[picked[start]]),
                        float(times[ends[stop - 1]]),
                        f"{name} outside its limits from t = {times[picked[start]]:.6g} s to "
                        f"{times[ends[stop - 1]]:.6g} s",
                    )
                )
        return out


def _saturations(times, requested, limits) -> list[Event]:
    zeros = np.zeros_like(requested)
    demand = DynamicsResult(times, requested, zeros, zeros, zeros)
    out = []
    for e in check_actuators(demand, ActuatorLimits(torque=limits[:3], force=limits[3:])):
        out.append(
            Event(
                "saturation",
                e.actuator,
                e.start,
                e.end,
                f"{e.actuator} saturated from t = {e.start:.6g} s to {e.end:.6g} s: "
                f"{e.quantity} {e.peak:.6g} {e.unit} asked for at t = {e.peak_time:.6g} s, "
                f"limit {e.limit:.6g} {e.unit}",
            )
        )
    return out
