"""Motor angles and piston lengths against the roll angle and against z, by the inverse
kinematics at the current pose (the thesis's figures 4.17 and 4.18)."""

from __future__ import annotations

import math

import numpy as np

from hybridpm import inverse_kinematics
from hybridpm.model.units import actuators_to_display

from ..binding import SETTLE
from ..jobs import Coalescer
from .base import View
from .charts import add_actuator_chart, chart_data

#: Samples of the roll and z plots, and their default ranges (deg; fractions of the stroke).
PLOT_SAMPLES = 181
ROLL_RANGE = (-45.0, 45.0)
Z_RANGE = (0.5, 1.5)
#: Names and units of the plot ranges in messages.
RANGE_NAMES = {"roll": ("Roll range", "deg"), "z": ("z range", "mm")}
#: Seconds between two redraws of the plots.
REDRAW = 0.2


def range_value(label: str, unit: str, pair) -> tuple[float, float]:
    """A range box's (from, to); ValueError unless two finite numbers with from < to."""
    lo, hi = (float(v) for v in pair)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(
            f"{label} must be two finite numbers, from < to ({unit}), got {lo:g}, {hi:g}"
        )
    return lo, hi


class FiguresView(View):
    """``Roll range (deg)`` and ``z range (mm)`` with a chart of the actuators over each."""

    def build(self) -> None:
        gui = self.gui
        s = self.state.design.stroke
        self.ranges = {"roll": ROLL_RANGE, "z": (Z_RANGE[0] * s, Z_RANGE[1] * s)}
        self._key: tuple | None = None
        with gui.add_folder("Actuators against roll and z (thesis figures 4.17, 4.18)"):
            self.inputs = {
                "roll": gui.add_vector2(
                    "Roll range (deg)",
                    self.ranges["roll"],
                    step=0.1,
                    hint="roll swept at the current position, pitch and yaw",
                ),
                "z": gui.add_vector2(
                    "z range (mm)",
                    self.ranges["z"],
                    step=1.0,
                    hint="z swept at the current x, y and orientation",
                ),
            }
            for field, handle in self.inputs.items():
                self.bind.on_change(
                    handle,
                    lambda field=field: self._on_range(field),
                    settle=SETTLE,
                    valid=lambda v, field=field: range_value(*RANGE_NAMES[field], v),
                )
            self.roll_chart = add_actuator_chart(
                gui, "Actuators against roll (figures 4.17, 4.18)", "roll (deg)"
            )
            self.z_chart = add_actuator_chart(gui, "Actuators against z", "z (mm)")
        self._redraw = Coalescer(self.ctx.scheduler, self.state.owner, self.redraw, REDRAW)
        self.on("settled", lambda _: self._redraw.request())
        self.redraw()

    def _on_range(self, field: str) -> None:
        handle = self.inputs[field]
        try:
            self.ranges[field] = range_value(*RANGE_NAMES[field], handle.value)
        except ValueError as exc:
            self.state.warn("Invalid range", f"{exc}; the previous range is kept")
            self.bind.write(handle, self.ranges[field])
            return
        self._redraw.request()

    def poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The roll samples (deg), their poses (K, 6), the z samples (mm), their poses."""
        pose = self.state.pose
        rolls = np.linspace(*self.ranges["roll"], PLOT_SAMPLES)
        zs = np.linspace(*self.ranges["z"], PLOT_SAMPLES)
        roll_poses = np.tile(pose, (PLOT_SAMPLES, 1))
        roll_poses[:, 3] = np.radians(rolls)
        z_poses = np.tile(pose, (PLOT_SAMPLES, 1))
        z_poses[:, 2] = zs
        return rolls, roll_poses, zs, z_poses

    def redraw(self) -> None:
        """Recompute both charts by the inverse kinematics (skipped when nothing changed)."""
        state = self.state
        key = (state.design, tuple(state.pose), self.ranges["roll"], self.ranges["z"])
        if key == self._key:
            return
        self._key = key
        rolls, roll_poses, zs, z_poses = self.poses()
        for chart, x, poses in ((self.roll_chart, rolls, roll_poses), (self.z_chart, zs, z_poses)):
            chart.data = chart_data(
                x, actuators_to_display(inverse_kinematics(state.design, poses))
            )
