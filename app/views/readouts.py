"""The readouts above the modes, always in sight and compact (two lines of actuator values,
one status line, one singularity line with its bar): the actuator values with the
reachability status (and, with a tool frame set, the tool's command and the pivot's
position), and the singularity class with the conditioning bar and its warning."""

from __future__ import annotations

import math

from hybridpm.model.toolframe import pivot_position
from hybridpm.model.units import actuators_to_display, pose_to_display

from ..state.pose import NEAR
from .base import View

#: Inverse condition number below which the bar turns from green to orange.
CAUTION = 0.1
GREEN, ORANGE, RED = "green", "orange", "red"


def bar_color(inverse_condition: float) -> str:
    """Colour of the conditioning bar: green, orange below :data:`CAUTION`, red below
    :data:`~app.state.pose.NEAR`."""
    if inverse_condition < NEAR:
        return RED
    return ORANGE if inverse_condition < CAUTION else GREEN


def command_text(command, pivot) -> str:
    """The tool line: the command (mm, deg) and the pivot in the base frame (mm)."""
    shown = pose_to_display(command)
    return (
        "**Tool command**: x, y, z "
        + ", ".join(f"{v:.2f}" for v in shown[:3])
        + " mm; roll, pitch, yaw "
        + ", ".join(f"{v:.2f}" for v in shown[3:])
        + " deg  \n**Pivot** (base frame): "
        + ", ".join(f"{v:.2f}" for v in pivot)
        + " mm"
    )


def status_text(reasons: list[str]) -> str:
    """The reachability line: every actuator and joint within its limits, or why not."""
    if not reasons:
        return "**Reachable**: every actuator and joint within its limits"
    return "**Out of limits**: " + "; ".join(reasons)


def values_text(values, unit: str) -> str:
    """One readout line: legs' values with two decimals, then the unit."""
    return ", ".join(f"{v:.2f}" for v in values) + f" {unit}"


class ReadoutsView(View):
    """``Motors`` 1-3 (deg) and ``Pistons`` 1-3 (mm) with two decimals, the reachability
    status, and the singularity readout."""

    def build(self) -> None:
        gui = self.gui
        with gui.add_folder("Input parameters"):
            # Read-only text keeps the two decimals that a number box would drop.
            self.motors = gui.add_text(
                "Motors", "", disabled=True, hint="Motor 1, 2, 3: angles in degrees"
            )
            self.pistons = gui.add_text(
                "Pistons", "", disabled=True, hint="Piston 1, 2, 3: lengths in mm"
            )
            self.status = gui.add_markdown("")
            self.tool_line = gui.add_markdown("", visible=False)
            self.singularity = gui.add_markdown("")
            self.bar = gui.add_progress_bar(0.0, color=GREEN)
            self.warning = gui.add_markdown("")
        self._near = ""
        self.on("readout", lambda _: self.show())
        self.on("tool", lambda _: self.show_tool())
        self.show(quietly=True)

    def show(self, quietly: bool = False) -> None:
        """Write the readouts of the current pose; announce entering a singularity's
        neighbourhood (not when ``quietly``)."""
        ps = self.state.pose_state
        shown = actuators_to_display(ps.actuators)
        self.motors.value = values_text(shown[:3], "deg")
        self.pistons.value = values_text(shown[3:], "mm")
        self.status.content = status_text(ps.reasons)
        self.show_tool()
        ic = ps.inverse_condition
        self.singularity.content = (
            f"**Singularity**: {ps.kind} &nbsp; **Inverse condition number**: {ic:.3f}"
        )
        # In whole percent (the line above gives the number): a small move then sends no
        # update for the bar.
        percent = 100.0 * float(ic)
        self.bar.value = float(min(max(round(percent), 0), 100)) if math.isfinite(percent) else 0.0
        self.bar.color = bar_color(ic)
        message = ps.warning()
        self.warning.content = f"**Warning**: {message}" if message else ""
        entering = ps.near and not self._near
        self._near = ps.near
        if entering and not quietly:
            self.state.say(f"Warning: {message}")
            self.state.notify("Near a singularity", message, "yellow")

    def show_tool(self) -> None:
        """The tool line, shown while a tool frame is set."""
        tool = self.state.tool
        self.tool_line.visible = tool is not None
        if tool is not None:
            self.tool_line.content = command_text(
                self.state.command, pivot_position(tool, self.state.pose)
            )
