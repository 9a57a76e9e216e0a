"""The Tool tab: a tool centre point and orientation on the platform and a pivot point for
rotations, as hexapod controllers have them (:mod:`hybridpm.model.toolframe`).

With a tool set the pose sliders show and set the tool's *command* (the tool turned about
the pivot by roll, pitch, yaw and moved by x, y, z), the readouts show it with the pivot's
position, and a saved recording holds the commands with the tool line; all zero is no tool.
"""

from __future__ import annotations

import numpy as np
import viser

from hybridpm.model.toolframe import ToolFrame

from ..binding import SETTLE
from .base import View

#: The boxes: ToolFrame part, label, hint.
FIELDS = (
    ("tcp", "TCP (mm)", "tool centre point in the platform frame: x, y, z"),
    (
        "orientation",
        "Tool orientation (deg)",
        "roll, pitch, yaw of the tool relative to the platform",
    ),
    (
        "pivot",
        "Pivot (mm)",
        "pivot point of rotations in the tool frame; 0, 0, 0 turns about the TCP",
    ),
)
INTRO = (
    "A tool on the platform and a pivot point for rotations. With a tool set, the *Pose* "
    "sliders are the tool's command: roll, pitch and yaw turn the tool about the pivot, "
    "which stays where it is; x, y, z move it. All zero is no tool (the sliders are the "
    "platform pose)."
)
#: Largest TCP or pivot coordinate, in multiples of the outer radius plus twice the stroke.
REACH = 10.0


class ToolView(View):
    """``TCP``, ``Tool orientation``, ``Pivot`` (applied once typing pauses) and
    ``Clear tool``."""

    title = "Tool"
    icon = viser.Icon.TOOL

    def build(self) -> None:
        gui = self.gui
        gui.add_markdown(INTRO)
        self.boxes = {}
        for name, label, hint in FIELDS:
            box = gui.add_vector3(
                label, (0.0, 0.0, 0.0), step=0.1 if name == "orientation" else 1.0, hint=hint
            )
            self.bind.on_change(
                box,
                self._apply,
                settle=SETTLE,
                valid=lambda v, name=name: self.frame(**{name: v}),
            )
            self.boxes[name] = box
        self.clear_button = gui.add_button("Clear tool", icon=viser.Icon.TRASH)
        self.bind.on_click(self.clear_button, lambda: self.state.set_tool(None))
        self.on("tool", lambda _: self.show())
        self.show()

    def frame(self, **values) -> ToolFrame:
        """The tool frame of the boxes, with ``values`` (tcp, orientation, pivot; mm and
        degrees) in place of theirs; ValueError names a bad part."""
        parts = {name: values.get(name, box.value) for name, box in self.boxes.items()}
        design = self.state.design
        reach = REACH * (design.outer_radius + 2.0 * design.stroke)
        for name in ("tcp", "pivot"):
            coords = np.asarray(parts[name], dtype=float)
            # ToolFrame names what is not finite; a huge offset would overflow downstream.
            if np.all(np.isfinite(coords)) and np.any(np.abs(coords) > reach):
                raise ValueError(f"{name} coordinates must lie within ±{reach:g} mm")
        return ToolFrame.from_display(
            list(parts["tcp"]) + list(parts["orientation"]), parts["pivot"]
        )

    def _apply(self) -> None:
        self.attempt("Invalid tool", lambda: self.state.set_tool(self.frame()), self.show)

    def show(self) -> None:
        """Put the boxes at the session's tool (zeros without one); boxes that already give
        it keep what was typed (degrees read back from radians can differ in the last digit)."""
        tool = self.state.tool or ToolFrame()
        try:
            if self.frame() == tool:
                return
        except ValueError:
            pass  # a refused value: the boxes go back to the tool
        shown = tool.to_display()
        with self.bind.quietly():
            self.boxes["tcp"].value = tuple(shown[:3])
            self.boxes["orientation"].value = tuple(shown[3:])
            self.boxes["pivot"].value = tuple(tool.pivot)
