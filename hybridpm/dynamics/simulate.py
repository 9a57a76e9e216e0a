"""Closed-loop simulation of a trajectory on the design's MuJoCo model (:mod:`.mjcf`).

The trajectory is the reference.  hybridpm's inverse dynamics are evaluated once at its
samples and interpolated between them (cubic Hermite for the actuator positions with their
rates, a cubic spline for the efforts).  With the actuator errors e = q_d - q and
edot = qdot_d - qdot (q measured), the controllers are

- ``computed-torque``: tau = tau_ff + Kp e + Kd edot, the inverse dynamics of the
  model's own mass properties as feedforward plus a PD on the actuator errors;
- ``pd``: tau = Kp e + Kd edot, no feedforward (so gravity leaves a steady error);
- ``feedforward``: tau = tau_ff alone (open loop: the machine drifts away from any error,
  exponentially, so only short motions stay close).

Kp = kp diag(M0) and Kd = kd diag(M0), where M0 holds the inertia factors
(:func:`~hybridpm.dynamics.lagrange.mass_matrix`) in the reset pose: kp (1/s^2) and kd (1/s)
mean the same for motors and pistons (the defaults, 900 and 60, make each loop about a
critically damped 30 rad/s).  The PD is MuJoCo's (each actuator's affine bias), so whole
chunks run in MuJoCo's ``rollout`` without Python in the loop; the controller acts at every
physics step, with the reference of the step's start and the feedforward of its midpoint
(an effort is held over the step), and the series are recorded at ``rate`` Hz, a whole
number of physics steps apart, none longer than ``max_timestep``.  Efforts beyond the
limits are clipped by the actuators' ``forcerange`` and reported as saturation.  Sensor
noise (seeded, Gaussian) on the measured actuator positions and rates enters the feedback
through the reference.

A :class:`Simulation` runs in chunks (:meth:`Simulation.step`), so a caller can show
progress, play back what has run and stop; :meth:`Simulation.result` gives the series so
far (:class:`~hybridpm.dynamics.simresult.SimulationResult`).  Kinematic series are in the
design unit and radians, efforts in SI (N m, N); the platform pose is MuJoCo's body pose.
MuJoCo's warnings are collected into the events instead of being printed (the warning
handler is swapped while MuJoCo runs; it is process-wide).
"""

from __future__ import annotations

import contextlib
import math
import time

import mujoco
import numpy as np
from mujoco import rollout
from scipy.interpolate import CubicSpline

from ..kinematics.inverse import reachability
from ..kinematics.trajectory import Trajectory, hermite
from ..model.design import Design
from ..model.units import DEFAULT_LENGTH_UNIT, length_scale
from .inverse import inverse_dynamics
from .lagrange import mass_matrix
from .massprops import MAX_MAGNITUDE, MassProperties
from .mjcf import DEFAULT_TIMESTEP, MjcfModel, build_model, model_massprops
from .simresult import NEAR_SINGULAR, Recorder, SimulationResult

#: Controller names.
CONTROLLERS = ("computed-torque", "pd", "feedforward")
#: Default control rate (Hz).
DEFAULT_RATE = 1000.0
#: Default gains (1/s^2 and 1/s), scaled by the inertia factors.
DEFAULT_KP, DEFAULT_KD = 900.0, 60.0
#: Rate (Hz) at which the simulated poses are checked for singularities and limits.
EVENT_RATE = 50.0
#: Most control steps of one simulation (200 s at 1 kHz), which bounds its memory.
MAX_STEPS = 200_001
#: Control steps per chunk of :meth:`Simulation.run`.
DEFAULT_CHUNK = 1000

_FULL_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS.value


class Simulation:
    """A trajectory tracked on the MuJoCo model of a design, run in chunks.

    Parameters
    ----------
    design : Design
        Lengths in ``length_unit`` (metres per unit or a unit name; default mm).
    massprops : MassProperties
        SI mass properties (massless leg bodies get stand-ins, see :mod:`.mjcf`; the
        feedforward uses the mass properties of the model).
    trajectory : Trajectory
        The reference (design unit); it must stay inside the design's limits.
    controller : str
        One of :data:`CONTROLLERS`.
    kp, kd : float or array (6,)
        Gains (1/s^2, 1/s), scaled by the inertia factors (see the module docstring); at
        most ``MAX_MAGNITUDE`` (1e12), like the noise.
    max_torque, max_force : float or array (3,)
        Effort limits (N m, N); inf for none.
    position_noise, rate_noise : float or array (6,)
        Standard deviations of the noise on the measured actuator positions (rad, design
        unit) and rates (rad/s, design unit/s).
    seed : int, optional
        Seed of the noise.
    rate : float
        Rate (Hz) of the recorded samples.
    max_timestep : float
        Longest physics step (s): the controller acts at every step, and a sample period
        is split into equal steps.
    near_singular : float
        Inverse condition number of a simulated pose below which it is reported as near a
        singularity.

    Raises
    ------
    ValueError
        On bad arguments (naming them), a trajectory outside the limits (with the first
        time and the reasons), a singular pose, or a model MuJoCo cannot compile.
    """

    def __init__(
        self,
        design: Design,
        massprops: MassProperties,
        trajectory: Trajectory,
        *,
        controller: str = "computed-torque",
        kp=DEFAULT_KP,
        kd=DEFAULT_KD,
        max_torque=math.inf,
        max_force=math.inf,
        position_noise=0.0,
        rate_noise=0.0,
        seed: int | None = None,
        rate: float = DEFAULT_RATE,
        max_timestep: float = DEFAULT_TIMESTEP,
        near_singular: float = NEAR_SINGULAR,
        length_unit=DEFAULT_LENGTH_UNIT,
    ):
        if controller not in CONTROLLERS:
            raise ValueError(
                f"unknown controller {controller!r}; use one of {', '.join(CONTROLLERS)}"
            )
        if not isinstance(trajectory, Trajectory):
            raise ValueError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
        scale = length_scale(length_unit)
        to_si = np.array([1.0] * 3 + [scale] * 3)
        self._noise = (
            _nonnegative("position_noise", position_noise) * to_si,
            _nonnegative("rate_noise", rate_noise) * to_si,
        )
        self._rng = np.random.default_rng(seed)
        self._times = _control_times(trajectory, _positive("rate", rate))
        period = float(self._times[1] - self._times[0])
        self._substeps = math.ceil(period / _positive("max_timestep", max_timestep) - 1e-9)
        _check_reachable(design, trajectory)
        self.controller, self.design, self.trajectory = controller, design, trajectory
        carried = model_massprops(design, massprops, scale)
        if controller == "feedforward":
            gains = (np.zeros(6), np.zeros(6))
        else:
            inertia = np.diag(mass_matrix(design, carried, design.reset_pose, scale))
            gains = (_nonnegative("kp", kp) * inertia, _nonnegative("kd", kd) * inertia)
        self.model: MjcfModel = build_model(
            design,
            carried,
            scale,
            max_torque=max_torque,
            max_force=max_force,
            timestep=period / self._substeps,
            gains=gains,
        )
        # A diverging state must stay visible (non-finite) instead of being reset.
        self.model.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self._gains = gains
        self._reference = inverse_dynamics(design, self.model.massprops, trajectory, scale)
        self._feedforward = CubicSpline(trajectory.times, self._reference.efforts, axis=0)
        # Actuator positions and poses with their rates, interpolated for the records.
        self._recorded_reference = (
            np.hstack([self._reference.positions, trajectory.poses]),
            np.hstack([self._reference.rates, trajectory.pose_rates]),
        )
        self.data = mujoco.MjData(self.model.model)
        self.model.set_state(self.data, trajectory.poses[0], trajectory.twists[0])
        stride = max(1, round(rate / EVENT_RATE))
        self._records = Recorder(
            self.total, design, self.model, gains, stride, _positive("near_singular", near_singular)
        )
        self._done = 0
        self._wall = 0.0
        self._diverged: float | None = None
        self._warnings: list[tuple[float, str]] = []
        self._unstable: list[str] = []

    @property
    def total(self) -> int:
        """Samples (control steps) of the whole simulation."""
        return self._times.size

    @property
    def progress(self) -> float:
        """Fraction of the samples simulated, in [0, 1]."""
        return self._done / self.total

    @property
    def done(self) -> bool:
        """True once every sample is simulated or the simulation diverged."""
        return self._done == self.total or self._diverged is not None

    def step(self, samples: int = DEFAULT_CHUNK) -> int:
        """Simulate up to ``samples`` more samples; returns how many were simulated."""
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
            raise ValueError(f"samples must be a positive integer, got {samples!r}")
        if self.done:
            return 0
        start = time.perf_counter()
        a = self._done
        b = min(a + int(samples), self.total)
        q_cmd, pose_cmd = self._commanded(a, b)
        b, rows = self._advance(a, b)
        self._records.finish(a, b, rows[: b - a], q_cmd[: b - a], pose_cmd[: b - a])
        self._done = b
        self._wall += time.perf_counter() - start
        return b - a

    def run(self, chunk: int = DEFAULT_CHUNK, progress=None) -> SimulationResult:
        """Simulate to the end in chunks of ``chunk`` samples and return :meth:`result`.

        ``progress(fraction)`` is called after each chunk; returning False stops early.
        """
        while not self.done:
            self.step(chunk)
            if progress is not None and progress(self.progress) is False:
                break
        return self.result()

    def result(self) -> SimulationResult:
        """The series simulated so far (all of them once :attr:`done`)."""
        n, rec = self._done, self._records
        times = self._times[:n]
        series = {
            name: getattr(rec, field)[:n].copy()
            for name, field in (
                ("commanded", "commanded"),
                ("poses", "poses"),
                ("commanded_actuators", "commanded_actuators"),
                ("actuators", "actuators"),
                ("actuator_rates", "rates"),
                ("efforts", "efforts"),
                ("requested", "requested"),
                ("position_error", "position_error"),
                ("orientation_error", "orientation_error"),
                ("constraint_gap", "gap"),
            )
        }
        return SimulationResult(
            times=times.copy(),
            events=tuple(rec.events(times, self._diverged, self._unstable, self._warnings)),
            controller=self.controller,
            wall_time=self._wall,
            complete=n == self.total and self._diverged is None,
            **series,
        )

    def _commanded(self, a: int, b: int):
        """Reference actuator positions (SI) and poses at samples a..b-1."""
        both, _ = hermite(self.trajectory.times, *self._recorded_reference, self._times[a:b])
        return both[:, :6], both[:, 6:]

    def _controls(self, t: np.ndarray) -> np.ndarray:
        """ctrl of the physics steps starting at times ``t``: with effort = ctrl - Kp q -
        Kd qdot, the control law (the reference and the feedforward of every step)."""
        kp, kd = self._gains
        traj, ref = self.trajectory, self._reference
        q_cmd, qd_cmd = hermite(traj.times, ref.positions, ref.rates, t)
        position_noise, rate_noise = self._noise
        if np.any(position_noise) or np.any(rate_noise):
            # One draw per step for both readings, so chunks of any size draw the same noise.
            noise = self._rng.normal(0.0, 1.0, (t.size, 2, q_cmd.shape[1]))
            q_cmd = q_cmd - noise[:, 0] * position_noise
            qd_cmd = qd_cmd - noise[:, 1] * rate_noise
        ctrl = kp * q_cmd + kd * qd_cmd
        if self.controller != "pd":
            # An effort is held over its step: the feedforward of the step's midpoint
            # makes up for that.
            mid = np.minimum(t + 0.5 * self.model.model.opt.timestep, traj.times[-1])
            ctrl += self._feedforward(mid)
        return ctrl

    def _advance(self, a: int, b: int) -> tuple[int, np.ndarray]:
        """Roll MuJoCo through samples a..b-1; returns the sample after the last good one
        (b unless the simulation diverged) and the sensor rows of samples a..b-1."""
        model, data, rec = self.model.model, self.data, self._records
        steps = min(b, self.total - 1) - a  # the last sample is recorded, not stepped
        substeps = self._substeps
        rows = np.empty((b - a, model.nsensordata))
        with _mujoco_warnings() as warnings:
            if steps:
                state = np.empty(mujoco.mj_stateSize(model, _FULL_STATE))
                mujoco.mj_getState(model, data, state, _FULL_STATE)
                dt = model.opt.timestep
                # Times from the start, so chunks of any size make the same steps.
                first = a * substeps
                starts = self._times[0] + dt * np.arange(first, first + steps * substeps)
                controls = self._controls(starts)
                rec.ctrl[a : a + steps] = controls[::substeps]
                states, sensors = rollout.rollout(
                    model, data, state, controls[None], initial_warmstart=data.qacc_warmstart[None]
                )
                rows[:steps] = sensors[0, ::substeps]
                mujoco.mj_setState(model, data, states[0, -1], _FULL_STATE)
            if steps < b - a:
                rec.ctrl[a + steps] = self._controls(self._times[a + steps :][:1])[0]
                data.ctrl[:] = rec.ctrl[a + steps]
                mujoco.mj_forward(model, data)
                rows[steps] = data.sensordata
        return a + self._good(a, rows, warnings), rows

    def _good(self, a: int, rows: np.ndarray, warnings: list[str]) -> int:
        """How many of the samples from a on (sensor ``rows``) precede a divergence; notes
        the divergence and MuJoCo's other warnings."""
        n = rows.shape[0]
        # Beyond mjMAXVAL MuJoCo counts a value as bad; a gap as wide as the platform means
        # the mechanism has come apart.
        bad = ~np.all(np.isfinite(rows) & (np.abs(rows) < 1e10), axis=1)
        gaps = np.linalg.norm(rows[:, self._records.gap_columns].reshape(-1, 6, 3), axis=2)
        bad |= np.max(gaps, axis=1) > self.model.scale * self.design.platform_outer
        good = int(np.argmax(bad)) if bad.any() else n
        unstable = [m for m in warnings if "unstable" in m]
        self._warnings += [(float(self._times[a]), m) for m in warnings if m not in unstable]
        if unstable:
            # MuJoCo's warnings of an unstable simulation end with "Time = T.".
            when = min(_warning_time(m, float(self._times[a + n - 1])) for m in unstable)
            good = min(good, int(np.searchsorted(self._times[a : a + n], when - 1e-12)))
        if good < n or unstable:
            self._diverged = float(self._times[a + min(good, n - 1)])
            self._unstable = unstable
        return good


def simulate(
    design: Design, massprops: MassProperties, trajectory: Trajectory, **options
) -> SimulationResult:
    """Run a whole :class:`Simulation` (same arguments) and return its result."""
    return Simulation(design, massprops, trajectory, **options).run()


def _warning_time(message: str, default: float) -> float:
    try:
        return float(message.rsplit("Time = ", 1)[1].rstrip("."))
    except (IndexError, ValueError):
        return default


@contextlib.contextmanager
def _mujoco_warnings():
    """Collect MuJoCo's warnings (which it prints otherwise) while the block runs."""
    previous = mujoco.get_mju_user_warning()
    caught: list[str] = []
    mujoco.set_mju_user_warning(caught.append)
    try:
        yield caught
    finally:
        mujoco.set_mju_user_warning(previous)


def _nonnegative(name: str, value) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (6,)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be one number or six, got {value!r}") from None
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > MAX_MAGNITUDE):
        raise ValueError(
            f"{name} must be finite, >= 0 and at most {MAX_MAGNITUDE:g}, got "
            + repr(np.asarray(value, dtype=float).tolist())
        )
    return arr


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")
    return float(value)


def _control_times(trajectory: Trajectory, rate: float) -> np.ndarray:
    if len(trajectory) < 2:
        raise ValueError("trajectory must have at least 2 samples")
    t0, t1 = float(trajectory.times[0]), float(trajectory.times[-1])
    steps = max(1, round((t1 - t0) * rate))
    if steps + 1 > MAX_STEPS:
        raise ValueError(
            f"the simulation would take {steps + 1} control steps ({t1 - t0:.6g} s at "
            f"{rate:g} Hz); the most is {MAX_STEPS}: shorten the trajectory or lower the rate"
        )
    return np.linspace(t0, t1, steps + 1)


def _check_reachable(design: Design, trajectory: Trajectory) -> None:
    reach = reachability(design, trajectory.poses)
    if not reach.ok.all():
        i = int(np.flatnonzero(~reach.ok)[0])
        raise ValueError(
            f"the trajectory leaves the design's limits at t = {trajectory.times[i]:.6g} s: "
            + "; ".join(reach.reasons(i))
        )
