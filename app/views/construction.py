"""The Construction tab: the radii and the stroke of the design.

A design may carry a built machine's own leg geometry (from a design file or a replayed
``.ikd`` file; shown by :mod:`app.views.geometry`).  A radius change then resets that
geometry to the thesis design of the new radii, with a message, unless *Keep leg geometry*
is ticked: the geometry's parts stay and only the parts it leaves out and the drawing
sizes follow the radii (:meth:`hybridpm.model.design.Design.with_changes`).  The stroke
never touches the geometry.
"""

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
GEOMETRY_NOTE = (
    "This design carries its own **leg geometry** (table below). A radius change resets it "
    "to the thesis design of the new radii, unless *Keep leg geometry* is ticked: then the "
    "geometry's base points, anchors, axes and offsets stay, and the radii move only the "
    "parts it leaves out and the drawing sizes."
)
RESET_NOTE = (
    "The leg geometry was reset to the thesis design of the new radii; open the design file "
    "again to get it back."
)


class ConstructionView(View):
    """``Inner radius``, ``Outer radius``, ``Max stroke`` (mm), applied once typing pauses;
    a value the core refuses shows its message and the previous value comes back.  With a
    leg geometry, ``Keep leg geometry`` and a note say what a radius change does."""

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
        self.keep_geometry = self.gui.add_checkbox(
            "Keep leg geometry",
            False,
            hint="on a radius change, keep the design's own base points, anchors, axes and "
            "offsets (unticked: reset them to the thesis design)",
        )
        self.geometry_note = self.gui.add_markdown(GEOMETRY_NOTE)
        self.message = self.gui.add_markdown("")
        self.on("design", lambda _: self.show())
        self.show()

    def _on_box(self, field: str) -> None:
        value = float(self.boxes[field].value)
        if value == getattr(self.state.design, field):
            return
        self.message.content = ""
        had_geometry = not self.state.design.is_nominal
        try:
            self.state.change_construction(
                field, value, keep_geometry=bool(self.keep_geometry.value)
            )
        except ValueError as exc:
            self.message.content = f"**Rejected**: {exc}"
            self.state.warn("Invalid construction", f"{exc}; the previous value is kept")
            self.show()
            return
        if had_geometry and self.state.design.is_nominal:
            self.message.content = RESET_NOTE
            self.state.notify("Leg geometry reset", RESET_NOTE)

    def show(self) -> None:
        """Put the boxes at the current design's values; the geometry note and box only
        for a design with a leg geometry."""
        design = self.state.design
        with self.bind.quietly():
            for field, box in self.boxes.items():
                box.value = getattr(design, field)
        self.keep_geometry.visible = self.geometry_note.visible = not design.is_nominal
