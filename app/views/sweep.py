"""The Sweep tab: move some actuators from the current pose and plot the platform's pose.

As the thesis's figures 4.3 to 4.16 (sections 4.2.1 to 4.2.5): the chosen actuators move
together over a range, the others held, and the platform position x, y, z and orientation
roll, pitch, yaw are plotted against the input, by path tracking (solid lines) and by the
Newton forward kinematics (dashed), with their largest disagreement.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from hybridpm.kinematics.sweep import THESIS_SWEEPS, SweepResult, sweep
from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.units import (
    ACTUATOR_ANGLES,
    ACTUATOR_UNITS,
    actuator_to_display,
    actuators_to_display,
    pose_to_display,
)

from ..jobs import Job
from .base import View
from .charts import placeholder

CUSTOM = "Custom"
DEFAULT_STEPS = 101
MAX_STEPS = 2001
#: Default motor range (deg) and piston range (fractions of the stroke) of a sweep.
MOTOR_RANGE = (60.0, 120.0)
PISTON_RANGE = (0.6, 1.4)
POSITION_COLORS = ("#dc2626", "#16a34a", "#2563eb")


def _pose_chart(gui, title: str, names: tuple[str, ...], y_label: str):
    series = [{"label": "input"}]
    for dashed in (False, True):
        for name, color in zip(names, POSITION_COLORS, strict=True):
            entry = {
                "label": f"{name} ({'Newton' if dashed else 'tracking'})",
                "stroke": color,
                "width": 1.5 if dashed else 2.0,
            }
            if dashed:
                entry["dash"] = (6.0, 4.0)
            series.append(entry)
    return gui.add_uplot(
        data=placeholder(7),
        series=tuple(series),
        title=title,
        scales={"x": {"time": False}},
        axes=({"label": "input"}, {"label": y_label}),
        aspect=1.4,
    )


class SweepView(View):
    """Sweep settings, the run button, the result text and the two pose charts.

    Attributes
    ----------
    result : SweepResult or None
        The last sweep.
    """

    title = "Sweep"
    icon = viser.Icon.CHART_DOTS

    def build(self) -> None:
        gui = self.gui
        self.result: SweepResult | None = None
        self._key: tuple | None = None
        s = self.state.design.stroke
        self.case = gui.add_dropdown(
            "Sweep",
            (*THESIS_SWEEPS, CUSTOM),
            initial_value="Motor 1",
            hint="the thesis's cases (sections 4.2.1 to 4.2.5) or a custom choice",
        )
        self.bind.on_change(self.case, self._on_case)
        with gui.add_folder("Custom actuators", visible=False) as self.custom_folder:
            self.custom = [gui.add_checkbox(f"Sweep {name}", False) for name in ACTUATOR_NAMES]
        self.motor_from = gui.add_number("Motors from (deg)", MOTOR_RANGE[0], step=0.1)
        self.motor_to = gui.add_number("Motors to (deg)", MOTOR_RANGE[1], step=0.1)
        self.piston_from = gui.add_number(
            "Pistons from (mm)", PISTON_RANGE[0] * s, min=0.0, step=1.0
        )
        self.piston_to = gui.add_number("Pistons to (mm)", PISTON_RANGE[1] * s, min=0.0, step=1.0)
        self.steps = gui.add_number("Steps", DEFAULT_STEPS, min=2, max=MAX_STEPS, step=1)
        self.run_button = gui.add_button("Run sweep", icon=viser.Icon.PLAYER_PLAY)
        self.bind.on_click(self.run_button, self.run)
        self.busy = gui.add_progress_bar(100.0, animated=True, visible=False)
        self.summary = gui.add_markdown("")
        self.sample = gui.add_slider(
            "Show sample",
            min=0,
            max=1,
            step=1,
            initial_value=0,
            disabled=True,
            hint="put the platform at this sample of the sweep (tracked pose)",
        )
        self.bind.on_change(self.sample, self._on_sample)
        self.position_chart = _pose_chart(
            gui, "Platform position (mm)", ("x", "y", "z"), "position (mm)"
        )
        self.orientation_chart = _pose_chart(
            gui, "Platform orientation (deg)", ("roll", "pitch", "yaw"), "angle (deg)"
        )
        self.job = Job(
            self.ctx.scheduler, self.state.owner, _compute, self._done, self._failed, name="sweep"
        )

    def _on_case(self) -> None:
        self.custom_folder.visible = self.case.value == CUSTOM

    def chosen(self) -> tuple[int, ...]:
        """Indices (0..5) of the actuators to sweep, from the case or the custom boxes."""
        if self.case.value == CUSTOM:
            return tuple(k for k, box in enumerate(self.custom) if box.value)
        return THESIS_SWEEPS[self.case.value]

    def _settings(self):
        """(actuators, ranges in radians and mm, steps) from the inputs; ValueError if bad."""
        chosen = self.chosen()
        if not chosen:
            raise ValueError("tick at least one actuator to sweep")
        bounds = {
            "Motors": (self.motor_from.value, self.motor_to.value),
            "Pistons": (self.piston_from.value, self.piston_to.value),
        }
        for name, pair in bounds.items():
            if not all(math.isfinite(float(v)) for v in pair):
                raise ValueError(f"the {name.lower()} range must be finite numbers")
        if any(not ACTUATOR_ANGLES[k] for k in chosen) and min(bounds["Pistons"]) <= 0:
            raise ValueError("piston lengths must be positive")
        steps = float(self.steps.value)
        if not (steps == int(steps) and 2 <= steps <= MAX_STEPS):
            raise ValueError(f"steps must be a whole number from 2 to {MAX_STEPS}, got {steps:g}")
        motor = np.radians(bounds["Motors"])
        ranges = [motor if ACTUATOR_ANGLES[k] else bounds["Pistons"] for k in chosen]
        return chosen, np.asarray(ranges, dtype=float), int(steps)

    def run(self) -> None:
        """Run the sweep from the current pose in the background and show it."""
        state = self.state
        try:
            chosen, ranges, steps = self._settings()
        except ValueError as exc:
            state.warn("Invalid sweep", f"{exc}; nothing was run")
            return
        self.run_button.disabled = True
        self.busy.visible = True
        self.job.start(state.design, state.pose.copy(), chosen, ranges, steps)

    def _failed(self, args, exc: Exception) -> None:
        self.run_button.disabled = False
        self.busy.visible = False
        self.state.warn("Invalid sweep", f"{exc}; nothing was run")

    def _done(self, args, result: SweepResult) -> None:
        design, pose, chosen, _, steps = args
        self.run_button.disabled = False
        self.busy.visible = False
        self.result, self._key = result, (design, pose)
        self._show(result)
        self.state.say(f"Sweep of {', '.join(ACTUATOR_NAMES[k] for k in chosen)}: {steps} samples")

    def _show(self, result: SweepResult) -> None:
        first = result.actuators[0]
        x = actuators_to_display(result.actuator_path)[:, first]
        x_label = f"{ACTUATOR_NAMES[first]} ({ACTUATOR_UNITS[first]})"
        if len(result.actuators) > 1:
            x_label += ", the others in step"
        tracked, newton = pose_to_display(result.tracked), pose_to_display(result.newton)
        for chart, cols in (
            (self.position_chart, slice(0, 3)),
            (self.orientation_chart, slice(3, 6)),
        ):
            chart.data = (x, *tracked[:, cols].T, *newton[:, cols].T)
            chart.axes = ({"label": x_label}, chart.axes[1])
        self.summary.content = describe(result)
        self.bind.write(self.sample, 0)
        self.sample.max = len(x) - 1
        self.sample.disabled = False

    def _on_sample(self) -> None:
        if self.result is None:
            return
        i = int(self.sample.value)
        design, _ = self._key
        if design != self.state.design:
            self.state.warn(
                "Sweep out of date", "the construction changed since this sweep: run it again"
            )
            return
        pose = self.result.tracked[i]
        if not np.all(np.isfinite(pose)):
            self.state.warn("Sample not reached", f"the tracking stopped before sample {i}")
            return
        self.state.set_pose(pose, source="sweep")


def _compute(design, pose, chosen, ranges, steps, progress) -> SweepResult:
    return sweep(design, pose, chosen, ranges, steps)


def describe(result: SweepResult) -> str:
    """The sweep's summary: what moved, the event, and the largest disagreement."""
    lo, hi = result.inputs[0], result.inputs[-1]
    moved = "; ".join(
        f"{ACTUATOR_NAMES[k]} {actuator_to_display(k, a):.2f} to "
        f"{actuator_to_display(k, b):.2f} {ACTUATOR_UNITS[k]}"
        for k, a, b in zip(result.actuators, lo, hi, strict=True)
    )
    lines = [f"**Swept**: {moved}; {len(result.inputs)} samples from the current pose."]
    if result.event == "none":
        lines.append("**Tracking**: followed to the end.")
    else:
        lines.append(f"**Tracking stopped**: {result.message}.")
    failed = int(np.sum(result.newton_status != "converged"))
    if failed:
        lines.append(f"**Newton**: no solution at {failed} of {len(result.inputs)} samples.")
    pos, ori = result.max_position_error, result.max_orientation_error
    if math.isnan(pos):
        lines.append("**Largest disagreement**: no sample solved by both routes.")
    else:
        lines.append(
            f"**Largest disagreement** between tracking and Newton: position "
            f"{pos:.3g} mm, orientation {math.degrees(ori):.3g} deg."
        )
    return "  \n".join(lines)
