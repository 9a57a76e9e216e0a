"""The design file and the leg geometry, under the Construction tab's boxes.

*Open design file* reads a JSON design file (:func:`hybridpm.io.designfile.parse_design`;
at most :data:`MAX_BYTES`; a bad file is refused with the field named and the construction
kept) and applies it, the built machine's leg geometry included; *Save design file*
downloads the current design as one (it reads back to the same design).  A design with a
leg geometry shows it leg by leg: base point, platform anchor, first U-joint axis and
actuator offset (reading = geometric value + offset).
"""

from __future__ import annotations

import numpy as np
import viser

from hybridpm.io.designfile import format_design, parse_design
from hybridpm.model.design import Design
from hybridpm.model.legs import ACTUATOR_LEGS, ACTUATOR_NAMES
from hybridpm.model.units import ACTUATOR_UNITS, actuators_to_display

from ..text import plain
from .base import View

#: Largest design file accepted (bytes).
MAX_BYTES = 2**20
#: Name of the downloaded design file.
SAVE_NAME = "design.json"
THESIS = (
    "**Leg geometry**: the thesis design of the radii (anchors on two circles, radial motor "
    "axes, no actuator offsets)."
)


def leg_offsets(design: Design) -> np.ndarray:
    """The actuator offset of each leg 1..6 in display units (motors deg, pistons mm)."""
    out = np.empty(6)
    out[ACTUATOR_LEGS] = actuators_to_display(design.derived.offsets)
    return out


def geometry_table(design: Design) -> str:
    """Markdown table of the leg geometry: per leg its actuator, base point and platform
    anchor (mm), first U-joint axis and actuator offset (deg or mm)."""
    d = design.derived
    names, units = np.empty(6, dtype=object), np.empty(6, dtype=object)
    names[ACTUATOR_LEGS], units[ACTUATOR_LEGS] = ACTUATOR_NAMES, ACTUATOR_UNITS
    offsets = leg_offsets(design)

    def triple(row, digits: int) -> str:
        return ", ".join(f"{v:.{digits}f}" for v in row)

    rows = [
        "| Leg | Actuator | Base point (mm) | Platform anchor (mm) | First U-joint axis | Offset |",
        "|---|---|---|---|---|---|",
    ]
    for v in range(6):
        rows.append(
            f"| {v + 1} | {names[v]} | {triple(d.base_points[v], 3)} | "
            f"{triple(d.platform_points[v], 3)} | {triple(d.joint_axes[v], 6)} | "
            f"{offsets[v]:.4f} {units[v]} |"
        )
    return "\n".join(rows)


class GeometryView(View):
    """``Open design file``, ``Save design file``, the file line and the geometry table."""

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Design file and leg geometry"):
            self.upload = gui.add_upload_button(
                "Open design file",
                icon=viser.Icon.FILE_UPLOAD,
                mime_type=".json,application/json",
                hint="a JSON design file (at most 1 MB), e.g. from hybridpm calibrate --out",
            )
            self.bind.on_upload(self.upload, self._on_upload)
            self.save_button = gui.add_button(
                "Save design file", icon=viser.Icon.DOWNLOAD, hint="the current design as JSON"
            )
            self.bind.on_click(self.save_button, self.save)
            self.info = gui.add_markdown("")
            self.table = gui.add_markdown("")
        #: The name (as uploaded) and design of the last file opened.
        self.opened: tuple[str, Design] | None = None
        self.on("design", lambda _: self.show())
        self.show()

    def _on_upload(self) -> None:
        uploaded = self.upload.value
        self.open_file(uploaded.name, uploaded.content)

    def open_file(self, name: str, content: bytes) -> bool:
        """Apply the design in the bytes of a design file; False (a message naming the
        field, the construction kept) when it is refused."""
        state = self.state
        try:
            if len(content) > MAX_BYTES:
                raise ValueError(
                    f"{len(content) / 2**20:.1f} MB, more than the {MAX_BYTES // 2**20} MB accepted"
                )
            try:
                text = bytes(content).decode("utf-8")
            except UnicodeDecodeError:
                raise ValueError("not UTF-8 text") from None
            design = parse_design(text)
        except ValueError as exc:
            state.warn("Invalid design file", f"{name}: {exc}; the construction is kept")
            return False
        self.opened = (name, design)
        state.open_design(name, design)
        self.show()
        return True

    def save(self) -> None:
        """Download the current design as a design file."""
        data = format_design(self.state.design).encode("utf-8")
        self.ctx.surface.download(SAVE_NAME, data)
        self.state.say(f"Design saved to: {SAVE_NAME}")

    def show(self) -> None:
        """The geometry table of the current design (a line for the thesis geometry)."""
        design = self.state.design
        self.table.content = THESIS if design.is_nominal else geometry_table(design)
        if self.opened is not None:
            name, opened = self.opened
            same = opened == design
            self.info.content = (
                f"**Opened** {plain(name)}." if same else f"Changed since {plain(name)} was opened."
            )
