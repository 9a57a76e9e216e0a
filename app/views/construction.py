"""The Construction tab: the radii and the stroke of the design."""

from __future__ import annotations

import viser

from ..binding import SETTLE
from .base import View

#: Construction boxes: design field, label, hint.
FIELDS = (
    ("inner_radius", "Inner radius", "r_a of the motor legs (mm)"),
    ("outer_radius", "Outer radius", "r_b of the piston legs (mm); must exceed the inner radius"),
    ("stroke", "Max stroke", "maximum piston stroke (mm); the reset height"),
)


class ConstructionView(View):
    """``Inner radius``, ``Outer radius``, ``Max stroke`` (mm), applied once typing pauses;
    a value the core refuses shows its message and the previous value comes back."""

    title = "Construction"
    icon = viser.Icon.TOOLS

    def build(self) -> None:
        design = self.state.design
        self.boxes = {}
        for field, label, hint in FIELDS:
            box = self.gui.add_number(label, getattr(design, field), min=1.0, step=1.0, hint=hint)
            self.bind.on_change(
                box,
                lambda field=field: self._on_box(field),
                settle=SETTLE,
                valid=lambda v, field=field: self.state.design.with_changes(**{field: float(v)}),
            )
            self.boxes[field] = box
        self.message = self.gui.add_markdown("")
        self.on("design", lambda _: self.show())

    def _on_box(self, field: str) -> None:
        value = float(self.boxes[field].value)
        if value == getattr(self.state.design, field):
            return
        self.message.content = ""
        try:
            self.state.change_construction(field, value)
        except ValueError as exc:
            self.message.content = f"**Rejected**: {exc}"
            self.state.warn("Invalid construction", f"{exc}; the previous value is kept")
            self.show()

    def show(self) -> None:
        """Put the boxes at the current design's values."""
        with self.bind.quietly():
            for field, box in self.boxes.items():
                box.value = getattr(self.state.design, field)
