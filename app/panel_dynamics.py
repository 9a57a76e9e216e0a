"""The Dynamics tab: actuator torques and forces along a platform motion (issue 6).

Mass properties and a trajectory are entered in the tab; *Compute* runs the inverse
dynamics and plots the three motor torques and the three piston forces over time.  A folder
below the actuator readouts shows, at every pose change, the efforts that hold the platform
at rest there and, during the demonstration, the efforts of the motion itself.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np
import viser
from viser import uplot

from hybridpm import conditioning, reachability
from hybridpm.dynamics.inverse import DynamicsResult, inverse_dynamics
from hybridpm.dynamics.massprops import MassProperties
from hybridpm.dynamics.statics import holding_efforts
from hybridpm.io.ikd import IKDData
from hybridpm.kinematics.trajectory import (
    COORDINATES,
    Trajectory,
    circle,
    from_samples,
    hold,
    quintic,
    sine,
)
from hybridpm.model.design import Design
from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.units import DEFAULT_LENGTH_UNIT, length_scale

MOTIONS = ("Quintic to target", "Circle", "Sine", "Hold", "Recording")
#: Most samples a trajectory may have in the app (the plots hold every one).
MAX_SAMPLES = 20_000
#: Inverse condition number below which a trajectory is flagged near-singular (as the
#: ``hybridpm dynamics`` command does).
NEAR_SINGULAR = 1e-3
COLORS = ("#2563eb", "#16a34a", "#dc2626")
INTRO = (
    "Efforts in SI units: motor torques (N m) and piston forces (N), positive towards "
    "increasing angle and length. Motions start from, or are centred on, the current pose; "
    "*Recording* uses the samples of the File tab."
)
_SCALE = length_scale(DEFAULT_LENGTH_UNIT)


@dataclass(frozen=True)
class MassInputs:
    """The accepted mass-property inputs, in the panel's units (kg, mm, kg m^2)."""

    platform_mass: float = 100.0
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    motor_inertia: float = 0.0
    rod_mass: float = 0.0

    def build(self, design: Design) -> MassProperties:
        """SI mass properties: a uniform triangular plate through the outer anchors of
        ``design`` and a point payload at ``payload_offset`` (mm, platform frame)."""
        return MassProperties.uniform(
            self.platform_mass,
            design.platform_outer * _SCALE,
            payload=self.payload_mass,
            payload_com=np.asarray(self.payload_offset, dtype=float) * _SCALE,
            motor_inertia=self.motor_inertia,
            rod_mass=self.rod_mass,
        )


_MASS_LABELS = {
    "platform_mass": ("Platform mass (kg)", "a uniform triangular plate through the outer anchors"),
    "payload_mass": ("Payload (kg)", "a point mass fixed to the platform"),
    "payload_offset": ("Payload offset (mm)", "payload position in the platform frame"),
    "motor_inertia": (
        "Motor link inertia (kg m²)",
        "inertia of each rotating input link about its motor axis",
    ),
    "rod_mass": ("Piston rod mass (kg)", "mass of each translating input link"),
}


def live_efforts(
    design: Design, massprops: MassProperties, poses, rate: float
) -> tuple[np.ndarray, np.ndarray | None]:
    """Efforts at the last of ``poses`` (K, 6): holding it at rest and, moving through it.

    Parameters
    ----------
    poses : array (K, 6)
        Consecutive poses (mm, radians), the current one last.
    rate : float
        Sample rate of ``poses`` (Hz).

    Returns
    -------
    holding : array (6,)
        Motor torques (N m) and piston forces (N) holding the last pose at rest.
    moving : array (6,) or None
        With K >= 3, the efforts of the motion through the last three poses, whose rates
        and accelerations are second-order backward differences (the derivatives at the
        end of the parabola through them); None otherwise.
    """
    p = np.array(poses, dtype=float).reshape(-1, 6)
    if len(p) < 3:
        return holding_efforts(design, massprops, p[-1]), None
    p = p[-3:]
    p[:, 3:] = np.unwrap(p[:, 3:], axis=0)
    velocity = (3 * p[2] - 4 * p[1] + p[0]) * rate / 2
    acceleration = (p[2] - 2 * p[1] + p[0]) * rate**2
    still = np.zeros(6)
    # One batch of two samples: the pose at rest, then the same pose in motion.
    both = Trajectory(
        np.array([0.0, 1.0]),
        np.stack([p[2], p[2]]),
        np.stack([still, velocity]),
        np.stack([still, acceleration]),
    )
    efforts = inverse_dynamics(design, massprops, both).efforts
    return efforts[0], efforts[1]


def _effort_text(k: int, value: float) -> str:
    digits = 2 if k < 3 else 1
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def _plot(gui, title: str, names, unit: str):
    series = [uplot.Series(label="t (s)")] + [
        uplot.Series(label=name, stroke=color, width=2)
        for name, color in zip(names, COLORS, strict=True)
    ]
    empty = np.zeros(2)
    return gui.add_uplot(
        (np.array([0.0, 1.0]), empty, empty, empty),
        tuple(series),
        title=title,
        scales={"x": uplot.Scale(time=False)},
        axes=(uplot.Axis(label="t (s)"), uplot.Axis(label=unit)),
        aspect=1.6,
        visible=False,
    )


class DynamicsPanel:
    """State and GUI of the Dynamics tab of one session."""

    def __init__(self, session):
        self.session = session
        self.mass = MassInputs()
        #: The last result shown.
        self.result: DynamicsResult | None = None
        #: Live efforts at the current pose: holding (6,) and moving (6,) or None.
        self.holding: np.ndarray | None = None
        self.moving: np.ndarray | None = None
        self._history: deque[np.ndarray] = deque(maxlen=3)
        self._cache: tuple[Design, MassInputs, MassProperties] | None = None
        self._request = 0
        gui = session.client.gui
        # Just below the actuator readouts (the Input parameters folder), above the tabs.
        with gui.add_folder("Actuator efforts", order=session.tabs.order - 0.5):
            self.live_table = gui.add_markdown("")
        with session.tabs.add_tab("Dynamics", viser.Icon.ENGINE):
            gui.add_markdown(INTRO)
            with gui.add_folder("Mass properties"):
                self.mass_handles = {}
                for field, (label, hint) in _MASS_LABELS.items():
                    value = getattr(self.mass, field)
                    if isinstance(value, tuple):
                        handle = gui.add_vector3(label, value, step=1.0, hint=hint)
                    else:
                        handle = gui.add_number(label, value, step=0.001, hint=hint)
                    handle.on_update(lambda _, field=field: self._on_mass(field))
                    self.mass_handles[field] = handle
            with gui.add_folder("Trajectory"):
                self.motion = gui.add_dropdown("Motion", MOTIONS, initial_value=MOTIONS[0])
                self.motion.on_update(lambda _: self._on_motion())
                self.params = self._parameters(gui, session.design)
                self._show_parameters()
            self.compute_button = gui.add_button("Compute", icon=viser.Icon.PLAYER_PLAY)
            self.compute_button.on_click(lambda _: self.compute())
            self.progress = gui.add_progress_bar(100.0, animated=True, visible=False)
            self.message = gui.add_markdown("")
            self.peaks = gui.add_markdown("")
            self.torque_plot = _plot(gui, "Motor torques (N m)", ACTUATOR_NAMES[:3], "N m")
            self.force_plot = _plot(gui, "Piston forces (N)", ACTUATOR_NAMES[3:], "N")
        session.on_pose_change.append(self._note_pose)
        session.analysis_hooks.append(self.update_live)
        self.update_live()

    # ---------------------------------------------------------------- inputs
    @staticmethod
    def _parameters(gui, design: Design) -> dict:
        return {
            "target_position": gui.add_vector3(
                "Target position (mm)",
                (300.0, 0.0, design.stroke),
                step=1.0,
                hint="x, y, z of the goal pose; the motion starts at the current pose",
            ),
            "target_angles": gui.add_vector3(
                "Target angles (deg)", (0.0, 0.0, 0.0), step=0.1, hint="roll, pitch, yaw"
            ),
            "radius": gui.add_number(
                "Radius (mm)", 300.0, step=1.0, hint="horizontal circle about the current pose"
            ),
            "period": gui.add_number("Period (s)", 4.0, step=0.01, hint="time of one turn"),
            "turns": gui.add_number("Turns", 1.0, step=0.01),
            "coordinate": gui.add_dropdown("Coordinate", COORDINATES, initial_value="z"),
            "amplitude": gui.add_number(
                "Amplitude (mm or deg)", 200.0, step=0.1, hint="mm for x, y, z; deg for angles"
            ),
            "frequency": gui.add_number("Frequency (Hz)", 0.5, step=0.01),
            "duration": gui.add_number("Duration (s)", 2.0, step=0.01),
            "samples": gui.add_number(
                "Samples", 201, step=1, hint=f"evenly spaced samples, 2 to {MAX_SAMPLES:,}"
            ),
        }

    _SHOWN = {
        "Quintic to target": ("target_position", "target_angles", "duration"),
        "Circle": ("radius", "period", "turns"),
        "Sine": ("coordinate", "amplitude", "frequency", "duration"),
        "Hold": ("duration",),
        "Recording": (),
    }

    def _on_motion(self) -> None:
        with self.session.lock:
            self._show_parameters()

    def _show_parameters(self) -> None:
        shown = self._SHOWN[self.motion.value] + ("samples",)
        for name, handle in self.params.items():
            handle.visible = name in shown

    def _on_mass(self, field: str) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            handle = self.mass_handles[field]
            value = handle.value
            previous = getattr(self.mass, field)
            label = _MASS_LABELS[field][0]
            try:
                candidate = replace(self.mass, **{field: value})
                candidate.build(s.design)
            except ValueError as exc:
                s.warn(f"Invalid {label}", f"{exc}; the previous value {previous} is kept")
                with s._quietly():
                    handle.value = previous
                return
            self.mass = candidate
            s.say(f"{label} changed to: {value}")
            self.update_live()

    def massprops(self) -> MassProperties:
        """The SI mass properties of the accepted inputs for the session's design."""
        design = self.session.design
        if self._cache is None or self._cache[:2] != (design, self.mass):
            self._cache = (design, self.mass, self.mass.build(design))
        return self._cache[2]

    def _trajectory(self, kind: str, pose: np.ndarray, rows: np.ndarray) -> Trajectory:
        """The chosen motion from the parameter inputs; ValueError names a bad one."""
        v = {name: handle.value for name, handle in self.params.items()}
        n = v["samples"]
        if isinstance(n, int) and n > MAX_SAMPLES:
            raise ValueError(
                f"samples must be at most {MAX_SAMPLES:,} in the app, got {n:,} "
                "(the hybridpm dynamics command takes more)"
            )
        if kind == "Quintic to target":
            goal = np.concatenate([v["target_position"], np.radians(v["target_angles"])])
            return quintic(pose, goal, v["duration"], n)
        if kind == "Circle":
            return circle(pose, v["radius"], v["period"], n, v["turns"])
        if kind == "Sine":
            amplitude = v["amplitude"]
            if v["coordinate"] in COORDINATES[3:]:
                amplitude = math.radians(amplitude)
            return sine(pose, v["coordinate"], amplitude, v["frequency"], v["duration"], n)
        if kind == "Hold":
            return hold(pose, v["duration"], n)
        if len(rows) < 2:
            raise ValueError(
                f"the recording holds {len(rows)} sample(s); record at least 2 with "
                "Sample data in the File tab"
            )
        d = self.session.design
        record = IKDData(d.inner_radius, d.outer_radius, d.stroke, rows)
        return from_samples(record.times, record.poses, n)

    # --------------------------------------------------------------- compute
    def compute(self) -> bool:
        """Run the inverse dynamics of the chosen motion and show it; False if rejected.

        A rejected motion leaves the previous results on show.
        """
        s = self.session
        with s.lock:
            kind = self.motion.value
            design = s.design
            try:
                massprops = self.massprops()
                traj = self._trajectory(kind, s.pose.copy(), s.recording.rows())
            except ValueError as exc:
                self._reject(kind, str(exc))
                return False
            self._request += 1
            request = self._request
            self.progress.visible = True
        try:
            # Singular samples give NaN (reported below) or LinAlgError, not warnings.
            with np.errstate(invalid="ignore", divide="ignore"):
                result = inverse_dynamics(design, massprops, traj, DEFAULT_LENGTH_UNIT)
                inverse_condition = np.atleast_1d(conditioning(design, traj.poses)[0])
                reach = reachability(design, traj.poses)
        except ValueError as exc:
            with s.lock:
                self.progress.visible = False
                self._reject(kind, str(exc))
            return False
        with s.lock:
            if request != self._request:
                return False  # a later Compute has started; its result will be shown
            self.progress.visible = False
            bad = ~np.all(np.isfinite(result.efforts), axis=1)
            if bad.any():
                first = int(np.flatnonzero(bad)[0])
                why = "; ".join(reach.reasons(first))
                self._reject(
                    kind,
                    f"no finite efforts at t = {traj.times[first]:.4g} s, a singular pose"
                    + (f" ({why})" if why else ""),
                )
                return False
            self._show(kind, design, massprops, traj, result, reach, inverse_condition)
        return True

    def _reject(self, kind: str, why: str) -> None:
        self.message.content = f"**Not computed** ({kind}): {why}. The previous results are kept."
        self.session.warn("Dynamics not computed", why)

    def _show(self, kind, design, massprops, traj, result, reach, inverse_condition) -> None:
        s = self.session
        self.result = result
        t = result.times
        with s.client.atomic():
            self.torque_plot.data = (t, *result.torques.T)
            self.force_plot.data = (t, *result.forces.T)
            self.torque_plot.visible = self.force_plot.visible = True
            self.peaks.content = _peak_table(result)
            lines = [
                f"**Computed** ({kind}): {len(traj)} samples over {t[-1] - t[0]:.4g} s, "
                f"moving mass {massprops.moving.mass:g} kg"
            ]
            warnings = []
            bad = np.flatnonzero(~reach.ok)
            if bad.size:
                warnings.append(
                    f"{bad.size} samples outside the limits, first at t = {t[bad[0]]:.4g} s: "
                    + "; ".join(reach.reasons(int(bad[0])))
                )
            worst = int(np.argmin(inverse_condition))
            if inverse_condition[worst] < NEAR_SINGULAR:
                warnings.append(
                    f"near a singularity at t = {t[worst]:.4g} s (inverse condition number "
                    f"{inverse_condition[worst]:.3g}): efforts grow without bound there"
                )
            self.message.content = "\n\n".join(lines + [f"**Warning**: {w}" for w in warnings])
        peaks = result.peak_efforts
        s.say(
            f"Dynamics ({kind}): peak torques {', '.join(f'{v:.4g}' for v in peaks[:3])} N m, "
            f"forces {', '.join(f'{v:.4g}' for v in peaks[3:])} N"
        )
        for w in warnings:
            s.warn("Dynamics warning", w)

    # ------------------------------------------------------------------ live
    def _note_pose(self) -> None:
        """Keep the last demonstration poses for the moving estimate (every pose: cheap)."""
        s = self.session
        if s.demo_running:
            self._history.append(s.pose.copy())
        else:
            self._history.clear()

    def update_live(self) -> None:
        """Recompute the live efforts at the session's pose (a pose-change hook)."""
        # Imported here: the session module imports the panels.
        from .session import DEMO_RATE

        s = self.session
        # A history means the latest poses were the demonstration's (a pose by hand clears it).
        poses = list(self._history) if self._history else [s.pose]
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                self.holding, self.moving = live_efforts(
                    s.design, self.massprops(), poses, DEMO_RATE
                )
        except (ValueError, np.linalg.LinAlgError):
            self.holding = self.moving = None
        if self.holding is None or not np.all(np.isfinite(self.holding)):
            self.holding = self.moving = None
            self.live_table.content = "Efforts: not defined at this pose (singular)"
            return
        self.live_table.content = _live_table(self.holding, self.moving)


def _live_table(holding: np.ndarray, moving: np.ndarray | None) -> str:
    header = "| | holding |" + (" moving |" if moving is not None else "")
    rule = "|---|---:|" + ("---:|" if moving is not None else "")
    rows = []
    for k, name in enumerate(ACTUATOR_NAMES):
        unit = "N m" if k < 3 else "N"
        cells = [_effort_text(k, holding[k])]
        if moving is not None:
            cells.append(_effort_text(k, moving[k]))
        rows.append(f"| {name} ({unit}) | " + " | ".join(cells) + " |")
    return "\n".join([header, rule, *rows])


def _peak_table(result: DynamicsResult) -> str:
    peaks, speeds = result.peak_efforts, result.peak_rates
    at = result.times[np.argmax(np.abs(result.efforts), axis=0)]
    rows = ["| | peak effort | at t (s) | peak speed |", "|---|---:|---:|---:|"]
    for k, name in enumerate(ACTUATOR_NAMES):
        unit, speed_unit = ("N m", "rad/s") if k < 3 else ("N", "m/s")
        rows.append(
            f"| {name} | {peaks[k]:.4g} {unit} | {at[k]:.4g} | {speeds[k]:.4g} {speed_unit} |"
        )
    return "\n".join(rows)


def build(session) -> None:
    """Add the Dynamics tab and the live-efforts folder to ``session``."""
    session.dynamics_panel = DynamicsPanel(session)
