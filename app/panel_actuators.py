"""The Actuators tab: drive the motors and pistons by live forward kinematics.

Moving a slider runs :func:`hybridpm.tracking.live_step` from the current pose to the new
input, so the platform follows the assembly mode it is in.  A target that cannot be
reached (no convergence, a singularity met or crossed, the limits) leaves the platform
where it was, puts the slider back and says why.  The tab also finds the other assembly
modes of the current inputs (drawn as ghosts) and plots the actuators' recent history.
"""

from __future__ import annotations

import math
import time

import numpy as np
import viser

from hybridpm import Design, forward_kinematics
from hybridpm.kinematics.tracking import live_step
from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.pose import pose_distance, wrap_angle

from .ghosts import GhostPlatforms
from .history_plot import ActuatorHistory, display_actuators

#: Slider steps of the motors (deg) and pistons (mm).
MOTOR_STEP = 0.01
PISTON_STEP = 0.1
#: Decimals of the motor and piston slider values.
DIGITS = (2, 1)
#: Poses closer than this (characteristic lengths, rotations weighted by it) are one mode.
SAME_MODE = 1e-6
#: A refusal repeated within this time (s) is not notified again (a slider dragged on).
REPEAT_SECONDS = 3.0


def unit(k: int) -> str:
    """Display unit of actuator ``k`` (0..5)."""
    return "deg" if k < 3 else "mm"


def shown(k: int, value: float) -> float:
    """Value of actuator ``k`` as displayed: a motor angle (rad) in degrees, a piston in mm."""
    return math.degrees(value) if k < 3 else float(value)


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


class ActuatorPanel:
    """Actuator sliders with live forward kinematics, and the assembly-mode search.

    Attributes
    ----------
    sliders : list of viser slider handles
        ``Motor 1``-``Motor 3`` (deg) and ``Piston 1``-``Piston 3`` (mm).
    ghosts : GhostPlatforms
        The other assembly modes shown in the scene.
    last_refusal : str
        The message of the last refused target ("" after a step that was taken).
    """

    def __init__(self, session):
        self.session = session
        gui = session.client.gui
        self._design = session.design
        self.last_refusal = ""
        self._last_warning = ("", -math.inf)
        self._searching = False
        self._ghost_key: tuple | None = None
        self.ghosts = GhostPlatforms(session.client.scene)
        with session.tabs.add_tab("Actuators", viser.Icon.ADJUSTMENTS):
            self.sliders = []
            shown = display_actuators(session.actuators)
            for k, ((lo, hi), value) in enumerate(
                zip(slider_ranges(session.design), shown, strict=True)
            ):
                slider = gui.add_slider(
                    ACTUATOR_NAMES[k],
                    min=lo,
                    max=hi,
                    step=MOTOR_STEP if k < 3 else PISTON_STEP,
                    initial_value=float(np.clip(round(value, DIGITS[k >= 3]), lo, hi)),
                    hint=f"{unit(k)}; the platform follows by forward kinematics",
                )
                slider.on_update(lambda _, k=k: self._on_slider(k))
                self.sliders.append(slider)
            self.step_status = gui.add_markdown("")
            with gui.add_folder("Assembly modes"):
                self.modes_button = gui.add_button(
                    "Show assembly modes",
                    icon=viser.Icon.GHOST,
                    hint="find the other platform poses for the same inputs",
                )
                self.modes_button.on_click(lambda _: self.show_modes())
                self.hide_button = gui.add_button("Hide assembly modes", disabled=True)
                self.hide_button.on_click(lambda _: self.hide_modes("hidden"))
                self.search_bar = gui.add_progress_bar(100.0, animated=True, visible=False)
                self.modes_text = gui.add_markdown("")
            self.history = ActuatorHistory(session)

    # ------------------------------------------------------------ live steps
    def _on_slider(self, k: int) -> None:
        if self.session._quiet or self.session.closed:
            return
        with self.session.lock:
            self.move(k, float(self.sliders[k].value))

    def move(self, k: int, value: float) -> bool:
        """Move actuator ``k`` (0..5) to ``value`` (deg or mm) from the current pose.

        Returns True when the platform got there; otherwise it stays, the sliders show the
        actuators of its pose again and the user is told why.
        """
        s = self.session
        with s.lock:
            if not math.isfinite(value):
                self._refuse(k, value, "the value must be a finite number", "invalid")
                return False
            if s.demo_running:
                s.stop_demo("actuators moved by hand")
            current = s.actuators.copy()
            target = current.copy()
            target[k] = math.radians(value) if k < 3 else value
            # Out of limits already: let the actuators bring the platform back in.
            within = bool(s.reach.ok[0])
            try:
                step = live_step(s.design, s.pose, target, actuators=current, limits=within)
            except ValueError as exc:
                self._refuse(k, value, str(exc), "invalid")
                return False
            if not step.ok:
                self._refuse(k, value, self._explain(k, current, target, step), step.event)
                return False
            self.last_refusal = ""
            self.step_status.content = ""
            s.set_pose(step.pose, sliders=True)
            return True

    @staticmethod
    def _explain(k: int, current: np.ndarray, target: np.ndarray, step) -> str:
        """Why a live step stopped, and how far the actuator got on the way."""
        reason = step.reason
        delta = target[k] - current[k]
        done = step.reached_actuators[k] - current[k]
        if k < 3:
            delta, done = wrap_angle(delta), wrap_angle(done)
        fraction = float(done / delta) if delta else 0.0
        if fraction <= 0.0:
            return f"at the start the move {reason}"
        return (
            f"{fraction:.0%} of the way (at {ACTUATOR_NAMES[k]} = "
            f"{shown(k, step.reached_actuators[k]):.2f} {unit(k)}) the move {reason}"
        )

    def _refuse(self, k: int, value: float, why: str, event: str) -> None:
        s = self.session
        text = (
            f"{ACTUATOR_NAMES[k]} = {value:.2f} {unit(k)} is not reached: {why}. "
            "The platform stays at its last good pose."
        )
        self.last_refusal = text
        self.step_status.content = f"**Not reached**: {text}"
        self.follow()
        key, when = self._last_warning
        now = time.monotonic()
        if key != (k, event) or now - when > REPEAT_SECONDS:
            s.warn("Target not reached", text)
        self._last_warning = ((k, event), now)

    # ------------------------------------------------------------ pose hook
    def follow(self) -> None:
        """Put the sliders at the actuators of the current pose, quietly (a pose hook)."""
        s = self.session
        with s.client.atomic(), s._quietly():
            if s.design != self._design:
                self._design = s.design
                for slider, (lo, hi) in zip(self.sliders, slider_ranges(s.design), strict=True):
                    slider.min, slider.max = lo, hi
            for k, (slider, value) in enumerate(
                zip(self.sliders, display_actuators(s.actuators), strict=True)
            ):
                # Rounded to the slider's step, as the browser shows it.
                value = round(float(value), DIGITS[k >= 3])
                slider.value = float(np.clip(value, slider.min, slider.max))
        if self._ghost_key is not None and not self._same_state(self._ghost_key):
            self.hide_modes("cleared: the pose changed")

    # ------------------------------------------------------- assembly modes
    def _state(self) -> tuple:
        s = self.session
        return (s.design, s.pose.copy(), s.actuators.copy())

    def _same_state(self, key: tuple) -> bool:
        design, pose, _ = key
        return design == self.session.design and np.array_equal(pose, self.session.pose)

    def show_modes(self) -> None:
        """Find every assembly mode of the current inputs and draw the others as ghosts.

        The search (a few seconds) runs without the session lock; its result is dropped
        if the pose changed meanwhile.
        """
        s = self.session
        with s.lock:
            if self._searching:
                return
            self._searching = True
            key = self._state()
            self.modes_button.disabled = True
            self.search_bar.visible = True
            self.modes_text.content = "Searching for the assembly modes..."
        design, pose, actuators = key
        try:
            found = forward_kinematics(design, actuators, pose, all_modes=True).pose
        finally:
            with s.lock:
                self._searching = False
                self.modes_button.disabled = False
                self.search_bar.visible = False
        with s.lock:
            if s.closed:
                return
            if not self._same_state(key):
                self.modes_text.content = "The pose changed during the search: press again."
                return
            length = design.characteristic_length
            other = pose_distance(found, np.broadcast_to(pose, found.shape), length) > (
                SAME_MODE * length
            )
            ghosts = found[np.atleast_1d(other)]
            self.ghosts.show(design, ghosts)
            self._ghost_key = key
            self.hide_button.disabled = False
            n = len(found)
            if n > len(ghosts):
                text = (
                    f"**{n} assembly modes** for these inputs: the current one and "
                    f"{len(ghosts)} other{'s' if len(ghosts) != 1 else ''}, drawn as "
                    "translucent ghosts."
                )
            else:
                text = (
                    f"**{n} assembly modes** found, none of them the current pose (it is "
                    "too close to a singularity for the solver); all drawn as ghosts."
                )
            self.modes_text.content = text
            s.say(f"Assembly modes: {n} found for the current inputs")

    def hide_modes(self, why: str = "hidden") -> None:
        """Remove the ghosts."""
        with self.session.lock:
            if self._ghost_key is None:
                return
            self.ghosts.clear()
            self._ghost_key = None
            self.hide_button.disabled = True
            self.modes_text.content = f"Assembly modes {why}."


def build(session) -> None:
    """Add the Actuators tab to a session (``session.actuator_panel``)."""
    panel = ActuatorPanel(session)
    session.actuator_panel = panel
    session.on_pose_change.append(panel.follow)
    session.on_pose_change.append(panel.history.add)
