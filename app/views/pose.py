"""The Pose tab: the six pose sliders, the demonstration and the reset."""

from __future__ import annotations

import math
import time

import viser

from hybridpm.model.units import pose_from_display, pose_to_display

from ..binding import SETTLE
from ..state.pose import pose_ranges
from ..state.shortcuts import KEYS_HELP, key_step
from .base import View

POSE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw")
_HINTS = ("mm", "mm", "mm", "deg, about x", "deg, about y", "deg, about z")
# Generous: the server sees the two clicks only after the browser (busy drawing with
# software WebGL) has passed them on, on a loaded machine over a second apart.
DOUBLE_CLICK_SECONDS = 1.5


#: Shown above the sliders while a tool frame is set.
TOOL_NOTE = (
    "**Tool frame** (Tool tab): the sliders are the tool's command, turning about the pivot."
)


class PoseView(View):
    """Sliders ``x``, ``y``, ``z`` (mm) and ``roll``, ``pitch``, ``yaw`` (deg), each with a
    number box; ``Demonstration`` (stopped by its box or a double-click on the 3D view) and
    ``Reset position``.  With a tool frame set the sliders show and set the command in it
    (:attr:`~app.state.session.SessionState.command`), else the platform pose."""

    title = "Pose"
    icon = viser.Icon.ARROWS_MOVE

    def build(self) -> None:
        gui, state = self.gui, self.state
        ranges = pose_to_display(pose_ranges(state.design).T).T
        self.tool_note = gui.add_markdown(TOOL_NOTE, visible=state.tool is not None)
        self.sliders = []
        for label, (lo, hi), hint, value in zip(
            POSE_LABELS, ranges, _HINTS, pose_to_display(state.command), strict=True
        ):
            slider = gui.add_slider(label, min=lo, max=hi, step=0.1, initial_value=value, hint=hint)
            self.bind.on_change(slider, self._on_slider, confirm=True)
            self.sliders.append(slider)
        self.demo_toggle = gui.add_checkbox(
            "Demonstration", False, hint="smooth random motions; double-click the 3D view to stop"
        )
        self.bind.on_change(self.demo_toggle, self._on_demo_toggle)
        self.reset_button = gui.add_button("Reset position", icon=viser.Icon.HOME)
        self.bind.on_click(self.reset_button, state.reset_position)
        self.key_step = gui.add_vector2(
            "Key step", state.keys.step, step=0.1, hint="mm, deg. " + KEYS_HELP
        )
        self.bind.on_change(
            self.key_step,
            self._on_key_step,
            settle=SETTLE,
            valid=lambda v: key_step(*v),
        )
        self._last_click = -math.inf
        self._click = self.bind.guarded(self._on_scene_click)
        self._clicks = False
        self.on("design", lambda _: self._set_ranges())
        self.on("readout", lambda _: self.show())
        self.on("tool", lambda _: self._show_tool())
        self.on("demo", lambda _: self._show_demo())

    def _on_slider(self) -> None:
        values = [float(s.value) for s in self.sliders]
        self.attempt(
            "Invalid pose",
            lambda: self.state.set_command(pose_from_display(values), source="user"),
            self.show,
            kept="the last pose is kept",
        )

    def _on_key_step(self) -> None:
        self.attempt(
            "Invalid key step",
            lambda: self.state.keys.set_step(*self.key_step.value),
            lambda: self.bind.write(self.key_step, self.state.keys.step),
        )

    def show(self) -> None:
        """Put the sliders at the current pose, or command in the tool frame (within their
        ranges); sliders that already give it keep what was typed (degrees read back from
        radians can differ in the last digit: a typed 3 would come back as 3.0)."""
        command = self.state.command
        given = pose_from_display([s.value for s in self.sliders]) == command
        for slider, value, keep in zip(self.sliders, pose_to_display(command), given, strict=True):
            if not keep:
                self.bind.follow(slider, min(max(float(value), slider.min), slider.max))

    def _show_tool(self) -> None:
        self.tool_note.visible = self.state.tool is not None
        self.show()

    def _set_ranges(self) -> None:
        ranges = pose_to_display(pose_ranges(self.state.design).T).T
        with self.bind.quietly():
            for slider, (lo, hi) in zip(self.sliders[:3], ranges[:3], strict=True):
                slider.min, slider.max = float(lo), float(hi)

    # --------------------------------------------------------- demonstration
    def _on_demo_toggle(self) -> None:
        if self.demo_toggle.value:
            self.state.start_demo()
        else:
            self.state.stop_demo("toggle")
        self._show_demo()  # also when nothing changed (a refused start)

    def _show_demo(self) -> None:
        running = self.state.demo_running
        self.bind.write(self.demo_toggle, running)
        if running != self._clicks:
            # Clicks on the 3D view are sent by the browser only while a callback exists.
            if running:
                self.scene.on_click()(self._click)
            else:
                self.scene.remove_click_callback(self._click)
            self._clicks = running

    def _on_scene_click(self) -> None:
        now = time.monotonic()
        if now - self._last_click <= DOUBLE_CLICK_SECONDS:
            self._last_click = -math.inf
            self.state.stop_demo("double-click")
        else:
            self._last_click = now
