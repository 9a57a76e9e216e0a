"""The Actuators tab: drive the motors and pistons by live forward kinematics.

Moving a slider runs :func:`hybridpm.kinematics.tracking.live_step` from the current pose to
the new input, so the platform follows the assembly mode it is in.  A target that cannot be
reached (no convergence, a singularity met or crossed, the limits) leaves the platform where
it was, puts the slider back and says why.  The tab also finds the other assembly modes of
the current inputs (drawn as ghosts) and plots the actuators' recent history.
"""

from __future__ import annotations

import math
import time

import numpy as np
import viser

from hybridpm import forward_kinematics
from hybridpm.kinematics.tracking import live_step
from hybridpm.model.design import Design
from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.pose import pose_distance, wrap_angle
from hybridpm.model.units import (
    ACTUATOR_ANGLES,
    ACTUATOR_UNITS,
    actuator_from_display,
    actuator_to_display,
    actuators_to_display,
)

from ..jobs import Job
from .base import View
from .charts import ActuatorHistory
from .ghosts import GhostPlatforms

#: Slider steps of the motors (deg) and pistons (mm), and their decimals.
MOTOR_STEP, PISTON_STEP = 0.01, 0.1
DIGITS = (2, 1)
#: Poses closer than this (characteristic lengths, rotations weighted by it) are one mode.
SAME_MODE = 1e-6
#: A refusal repeated within this time (s) is not notified again (a slider dragged on).
REPEAT_SECONDS = 3.0


def slider_ranges(design: Design) -> list[tuple[float, float]]:
    """Slider ranges (deg for motors, mm for pistons): the limits with room on both sides,
    so that a target beyond a limit can be asked for and is refused with the reason."""
    m_lo, m_hi = np.degrees(design.motor_range)
    p_lo, p_hi = design.piston_range
    # Rounded (and + 0.0 for a negative zero): degrees of a radian range carry round-off.
    motor = tuple(
        float(round(v, 6)) + 0.0 for v in (max(m_lo - 15.0, -180.0), min(m_hi + 15.0, 180.0))
    )
    piston = (0.5 * p_lo, p_hi + 0.5 * (p_hi - p_lo))
    return [motor] * 3 + [piston] * 3


def _digits(k: int) -> int:
    return DIGITS[0] if ACTUATOR_ANGLES[k] else DIGITS[1]


class ActuatorsView(View):
    """Sliders ``Motor 1``-``Motor 3`` (deg) and ``Piston 1``-``Piston 3`` (mm) with live
    forward kinematics, the assembly-mode search and the actuator history.

    Attributes
    ----------
    last_refusal : str
        The message of the last refused target ("" after a step that was taken).
    ghosts : GhostPlatforms
    """

    title = "Actuators"
    icon = viser.Icon.ADJUSTMENTS

    def build(self) -> None:
        gui, state = self.gui, self.state
        self.last_refusal = ""
        self._last_warning = ("", -math.inf)
        self._ghost_key: tuple | None = None
        self.ghosts = GhostPlatforms(self.scene)
        self.sliders = []
        values = actuators_to_display(state.actuators)
        for k, ((lo, hi), value) in enumerate(
            zip(slider_ranges(state.design), values, strict=True)
        ):
            slider = gui.add_slider(
                ACTUATOR_NAMES[k],
                min=lo,
                max=hi,
                step=MOTOR_STEP if ACTUATOR_ANGLES[k] else PISTON_STEP,
                initial_value=float(np.clip(round(value, _digits(k)), lo, hi)),
                hint=f"{ACTUATOR_UNITS[k]}; the platform follows by forward kinematics",
            )
            self.bind.on_change(
                slider, lambda k=k: self.move(k, float(self.sliders[k].value)), confirm=True
            )
            self.sliders.append(slider)
        self.step_status = gui.add_markdown("")
        with gui.add_folder("Assembly modes"):
            self.modes_button = gui.add_button(
                "Show assembly modes",
                icon=viser.Icon.GHOST,
                hint="find the other platform poses for the same inputs",
            )
            self.bind.on_click(self.modes_button, self.show_modes)
            self.hide_button = gui.add_button("Hide assembly modes", disabled=True)
            self.bind.on_click(self.hide_button, lambda: self.hide_modes("hidden"))
            self.search_bar = gui.add_progress_bar(100.0, animated=True, visible=False)
            self.modes_text = gui.add_markdown("")
        self.history = ActuatorHistory(self.ctx)
        self.search = Job(
            self.ctx.scheduler,
            state.owner,
            self._find_modes,
            self._show_modes,
            self._search_failed,
            name="assembly-modes",
        )
        self.on("design", lambda _: self._set_ranges())
        self.on("readout", lambda _: self.follow())

    # ------------------------------------------------------------ live steps
    def move(self, k: int, value: float) -> bool:
        """Move actuator ``k`` (0..5) to ``value`` (deg or mm) from the current pose.

        Returns True when the platform got there; otherwise it stays, the sliders show the
        actuators of its pose again and the user is told why.
        """
        state = self.state
        if not math.isfinite(value):
            self._refuse(k, value, "the value must be a finite number", "invalid")
            return False
        start = state.pose_state
        current = start.actuators.copy()
        target = current.copy()
        target[k] = actuator_from_display(k, value)
        try:
            # Out of limits already: let the actuators bring the platform back in.
            step = live_step(
                state.design,
                start.pose,
                target,
                actuators=current,
                known=start.known,
                limits=start.reachable,
            )
        except ValueError as exc:
            self._refuse(k, value, str(exc), "invalid")
            return False
        if not step.ok:
            self._refuse(k, value, self._explain(k, current, target, step), step.event)
            return False
        self.last_refusal = ""
        self.step_status.content = ""
        state.set_pose(step.pose, known=step.known, source="actuators")
        return True

    @staticmethod
    def _explain(k: int, current: np.ndarray, target: np.ndarray, step) -> str:
        """Why a live step stopped, and how far the actuator got on the way."""
        delta = target[k] - current[k]
        done = step.reached_actuators[k] - current[k]
        if ACTUATOR_ANGLES[k]:
            delta, done = wrap_angle(delta), wrap_angle(done)
        fraction = float(done / delta) if delta else 0.0
        if fraction <= 0.0:
            return f"at the start the move {step.reason}"
        reached = actuator_to_display(k, step.reached_actuators[k])
        return (
            f"{fraction:.0%} of the way (at {ACTUATOR_NAMES[k]} = {reached:.2f} "
            f"{ACTUATOR_UNITS[k]}) the move {step.reason}"
        )

    def _refuse(self, k: int, value: float, why: str, event: str) -> None:
        text = (
            f"{ACTUATOR_NAMES[k]} = {value:.2f} {ACTUATOR_UNITS[k]} is not reached: {why}. "
            "The platform stays at its last good pose."
        )
        self.last_refusal = text
        self.step_status.content = f"**Not reached**: {text}"
        self.follow()
        key, when = self._last_warning
        now = time.monotonic()
        if key != (k, event) or now - when > REPEAT_SECONDS:
            self.state.warn("Target not reached", text)
        self._last_warning = ((k, event), now)

    # ------------------------------------------------------------ following
    def follow(self) -> None:
        """Put the sliders at the actuators of the current pose, quietly."""
        for k, (slider, value) in enumerate(
            zip(self.sliders, actuators_to_display(self.state.actuators), strict=True)
        ):
            # Rounded to the slider's step, as the browser shows it.
            shown = min(max(round(float(value), _digits(k)), slider.min), slider.max)
            self.bind.follow(slider, shown)
        if self._ghost_key is not None and not self._same_state(self._ghost_key):
            self.hide_modes("cleared: the pose changed")

    def _set_ranges(self) -> None:
        with self.bind.quietly():
            for slider, (lo, hi) in zip(
                self.sliders, slider_ranges(self.state.design), strict=True
            ):
                slider.min, slider.max = lo, hi

    # ------------------------------------------------------------ assembly modes
    def _same_state(self, key: tuple) -> bool:
        design, pose, _ = key
        return design == self.state.design and np.array_equal(pose, self.state.pose)

    def show_modes(self) -> None:
        """Find every assembly mode of the current inputs in the background and draw the
        others as ghosts; the result is dropped if the pose changes meanwhile."""
        state = self.state
        self.modes_button.disabled = True
        self.search_bar.visible = True
        self.modes_text.content = "Searching for the assembly modes..."
        self.search.start((state.design, state.pose.copy(), state.actuators.copy()))

    @staticmethod
    def _find_modes(key: tuple, progress) -> np.ndarray:
        design, pose, actuators = key
        return forward_kinematics(design, actuators, pose, all_modes=True).pose

    def _end_search(self) -> None:
        self.modes_button.disabled = False
        self.search_bar.visible = False

    def _search_failed(self, args, exc: Exception) -> None:
        self._end_search()
        self.modes_text.content = "The assembly modes could not be found here."
        self.state.warn("Assembly modes not found", str(exc))

    def _show_modes(self, args, found: np.ndarray) -> None:
        (key,) = args
        self._end_search()
        if not self._same_state(key):
            self.modes_text.content = "The pose changed during the search: press again."
            return
        design, pose, _ = key
        length = design.characteristic_length
        other = (
            pose_distance(found, np.broadcast_to(pose, found.shape), length) > SAME_MODE * length
        )
        ghosts = found[np.atleast_1d(other)]
        self.ghosts.show(design, ghosts)
        self._ghost_key = key
        self.hide_button.disabled = False
        n = len(found)
        if n > len(ghosts):
            text = (
                f"**{n} assembly modes** for these inputs: the current one and {len(ghosts)} "
                f"other{'s' if len(ghosts) != 1 else ''}, drawn as translucent ghosts."
            )
        else:
            text = (
                f"**{n} assembly modes** found, none of them the current pose (it is too close "
                "to a singularity for the solver); all drawn as ghosts."
            )
        self.modes_text.content = text
        self.state.say(f"Assembly modes: {n} found for the current inputs")

    def hide_modes(self, why: str = "hidden") -> None:
        """Remove the ghosts."""
        if self._ghost_key is None:
            return
        self.ghosts.clear()
        self._ghost_key = None
        self.hide_button.disabled = True
        self.modes_text.content = f"Assembly modes {why}."
