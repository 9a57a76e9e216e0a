"""The Dynamics tab: actuator torques and forces along a platform motion (thesis chapter 5).

The mass properties entered here are the session's load (also used by the live efforts
above the modes); a motion and *Compute* run the inverse dynamics in the background and
plot the three motor torques and the three piston forces over time.
"""

from __future__ import annotations

import math

import numpy as np
import viser
from viser import uplot

from hybridpm import conditioning, reachability
from hybridpm.dynamics import DynamicsResult, inverse_dynamics
from hybridpm.kinematics.trajectory import (
    COORDINATES,
    Trajectory,
    circle,
    from_samples,
    hold,
    quintic,
    sine,
)
from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.units import DEFAULT_LENGTH_UNIT, pose_from_display

from ..binding import SETTLE
from ..jobs import Job
from ..state.load import LABELS as LOAD_LABELS
from .base import View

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
    "*Recording* uses the samples of the Record tab."
)
#: The motion parameters each motion uses ("samples" with every one).
SHOWN = {
    "Quintic to target": ("target_position", "target_angles", "duration"),
    "Circle": ("radius", "period", "turns"),
    "Sine": ("coordinate", "amplitude", "frequency", "duration"),
    "Hold": ("duration",),
    "Recording": (),
}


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


def check_samples(n):
    """``n`` (the Samples box); ValueError above :data:`MAX_SAMPLES`."""
    if isinstance(n, int) and n > MAX_SAMPLES:
        raise ValueError(
            f"samples must be at most {MAX_SAMPLES:,} in the app, got {n:,} "
            "(the hybridpm command line takes more)"
        )
    return n


def recorded_trajectory(recording, n: int) -> Trajectory:
    """A trajectory of ``n`` samples through the poses of the session's recording;
    ValueError when it holds fewer than two."""
    if len(recording) < 2:
        raise ValueError(
            f"the recording holds {len(recording)} sample(s); record at least 2 with "
            "Sample data in the Record tab"
        )
    return from_samples(recording.times, recording.poses, n)


def peak_table(result: DynamicsResult) -> str:
    """Markdown table of every actuator's peak effort, its time and its peak speed."""
    peaks, speeds = result.peak_efforts, result.peak_rates
    at = result.times[np.argmax(np.abs(result.efforts), axis=0)]
    rows = ["| | peak effort | at t (s) | peak speed |", "|---|---:|---:|---:|"]
    for k, name in enumerate(ACTUATOR_NAMES):
        unit, speed_unit = ("N m", "rad/s") if k < 3 else ("N", "m/s")
        rows.append(
            f"| {name} | {peaks[k]:.4g} {unit} | {at[k]:.4g} | {speeds[k]:.4g} {speed_unit} |"
        )
    return "\n".join(rows)


class DynamicsView(View):
    """Mass properties, the motion and its parameters, ``Compute``, the peaks and the plots.

    Attributes
    ----------
    result : DynamicsResult or None
        The last result shown.
    """

    title = "Dynamics"
    icon = viser.Icon.ENGINE

    def build(self) -> None:
        gui, state = self.gui, self.state
        self.result: DynamicsResult | None = None
        gui.add_markdown(INTRO)
        with gui.add_folder("Mass properties"):
            self.mass_handles = {}
            for field, (label, hint) in LOAD_LABELS.items():
                value = getattr(state.load, field)
                if isinstance(value, tuple):
                    handle = gui.add_vector3(label, value, step=1.0, hint=hint)
                else:
                    handle = gui.add_number(label, value, step=0.001, hint=hint)
                self.bind.on_change(
                    handle,
                    lambda field=field: self._on_mass(field),
                    settle=SETTLE,
                    valid=lambda v, field=field: state.load.changed(field, v, state.design),
                )
                self.mass_handles[field] = handle
        with gui.add_folder("Trajectory"):
            self.motion = gui.add_dropdown("Motion", MOTIONS, initial_value=MOTIONS[0])
            self.bind.on_change(self.motion, self._show_parameters)
            self.params = self._parameters(gui, state.design.stroke)
            self._show_parameters()
        self.compute_button = gui.add_button("Compute", icon=viser.Icon.PLAYER_PLAY)
        self.bind.on_click(self.compute_button, self.compute)
        self.progress = gui.add_progress_bar(100.0, animated=True, visible=False)
        self.message = gui.add_markdown("")
        self.peaks = gui.add_markdown("")
        self.torque_plot = _plot(gui, "Motor torques (N m)", ACTUATOR_NAMES[:3], "N m")
        self.force_plot = _plot(gui, "Piston forces (N)", ACTUATOR_NAMES[3:], "N")
        self.job = Job(
            self.ctx.scheduler, state.owner, _compute, self._done, self._failed, name="dynamics"
        )
        self.on("load", lambda _: self._show_load())

    @staticmethod
    def _parameters(gui, stroke: float) -> dict:
        return {
            "target_position": gui.add_vector3(
                "Target position (mm)",
                (300.0, 0.0, stroke),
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

    def _show_parameters(self) -> None:
        shown = SHOWN[self.motion.value] + ("samples",)
        for name, handle in self.params.items():
            handle.visible = name in shown

    def _on_mass(self, field: str) -> None:
        label = LOAD_LABELS[field][0]
        previous = getattr(self.state.load, field)
        try:
            self.state.set_load(field, self.mass_handles[field].value)
        except ValueError as exc:
            self.state.warn(f"Invalid {label}", f"{exc}; the previous value {previous} is kept")
            self._show_load()

    def _show_load(self) -> None:
        with self.bind.quietly():
            for field, handle in self.mass_handles.items():
                handle.value = getattr(self.state.load, field)

    def trajectory(self, kind: str) -> Trajectory:
        """The chosen motion from the parameter inputs, about the current pose; ValueError
        names a bad one."""
        v = {name: handle.value for name, handle in self.params.items()}
        n, pose = check_samples(v["samples"]), self.state.pose.copy()
        if kind == "Quintic to target":
            goal = pose_from_display(np.concatenate([v["target_position"], v["target_angles"]]))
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
        return recorded_trajectory(self.state.recording, n)

    def compute(self) -> None:
        """Run the inverse dynamics of the chosen motion in the background and show it; a
        rejected motion leaves the previous results on show."""
        kind = self.motion.value
        try:
            traj = self.trajectory(kind)
        except ValueError as exc:
            self._reject(kind, str(exc))
            return
        self.progress.visible = True
        self.job.start(kind, self.state.design, self.state.massprops, traj)

    def _reject(self, kind: str, why: str) -> None:
        self.message.content = f"**Not computed** ({kind}): {why}. The previous results are kept."
        self.state.warn("Dynamics not computed", why)

    def _failed(self, args, exc: Exception) -> None:
        self.progress.visible = False
        self._reject(args[0], str(exc))

    def _done(self, args, outcome) -> None:
        kind, design, massprops, traj = args
        result, reach, inverse_condition = outcome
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
            return
        self.result = result
        t = result.times
        self.torque_plot.data = (t, *result.torques.T)
        self.force_plot.data = (t, *result.forces.T)
        self.torque_plot.visible = self.force_plot.visible = True
        self.peaks.content = peak_table(result)
        lines = [
            f"**Computed** ({kind}): {len(traj)} samples over {t[-1] - t[0]:.4g} s, "
            f"moving mass {massprops.moving.mass:g} kg"
        ]
        warnings = []
        out = np.flatnonzero(~reach.ok)
        if out.size:
            warnings.append(
                f"{out.size} samples outside the limits, first at t = {t[out[0]]:.4g} s: "
                + "; ".join(reach.reasons(int(out[0])))
            )
        worst = int(np.argmin(inverse_condition))
        if inverse_condition[worst] < NEAR_SINGULAR:
            warnings.append(
                f"near a singularity at t = {t[worst]:.4g} s (inverse condition number "
                f"{inverse_condition[worst]:.3g}): efforts grow without bound there"
            )
        self.message.content = "\n\n".join(lines + [f"**Warning**: {w}" for w in warnings])
        peaks = result.peak_efforts
        self.state.say(
            f"Dynamics ({kind}): peak torques {', '.join(f'{v:.4g}' for v in peaks[:3])} N m, "
            f"forces {', '.join(f'{v:.4g}' for v in peaks[3:])} N"
        )
        for w in warnings:
            self.state.warn("Dynamics warning", w)


def _compute(kind, design, massprops, traj, progress):
    # Singular samples give NaN (reported) or LinAlgError (a ValueError), not warnings.
    with np.errstate(invalid="ignore", divide="ignore"):
        result = inverse_dynamics(design, massprops, traj, DEFAULT_LENGTH_UNIT)
        inverse_condition = np.atleast_1d(conditioning(design, traj.poses)[0])
        reach = reachability(design, traj.poses)
    return result, reach, inverse_condition
