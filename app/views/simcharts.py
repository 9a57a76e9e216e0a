"""The results of the Watch tab (Simulate mode): summary, events and charts of a simulation.

Three uPlot charts over time: the tracking error (position in mm on the left axis,
orientation in degrees on the right), the motor torques (N m) and the piston forces (N).
Events are shaded spans on them (saturations in red; near a singularity or outside a limit
in orange; spherical-joint gaps, divergence and MuJoCo's warnings in grey), widened to at
least one drawn point either side so a short one stays visible, and listed as text with
their exact times.
"""

from __future__ import annotations

import numpy as np

from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.units import flagged_to_display

from ..text import plain
from .base import View
from .charts import chart_data, placeholder

#: The shaded spans of the error chart: label, event kinds, fill colour.
SPANS = (
    ("saturation", ("saturation",), "rgba(220, 38, 38, 0.16)"),
    ("singularity or limit", ("singularity", "limit"), "rgba(234, 88, 12, 0.16)"),
    ("other event", ("constraint", "diverged", "warning"), "rgba(100, 116, 139, 0.16)"),
)
SATURATED_FILL = SPANS[0][2]
COLORS = ("#2563eb", "#16a34a", "#dc2626")
ERROR_COLORS = ("#1f4e9c", "#b45309")
#: Most events listed as text (all are shaded on the charts).
MAX_LISTED = 40


def _span(label: str, fill: str) -> dict:
    # On a hidden 0..1 scale, a value of 1 filled down to 0 shades the chart's height.
    return {
        "label": label,
        "scale": "span",
        "stroke": "rgba(0, 0, 0, 0)",
        "fill": fill,
        "width": 0,
        "points": {"show": False},
    }


def _chart(gui, title: str, lines: list[dict], spans: list[dict], axes: tuple):
    n = 1 + len(lines) + len(spans)
    scales = {s["scale"]: {"auto": True} for s in lines}
    return gui.add_uplot(
        data=placeholder(n),
        series=({"label": "t (s)"}, *lines, *spans),
        title=title,
        scales={"x": {"time": False}, **scales, "span": {"auto": False, "range": (0.0, 1.0)}},
        axes=({"label": "t (s)"}, *axes),
        aspect=1.6,
    )


def span_series(x: np.ndarray, events) -> np.ndarray:
    """1 at the times ``x`` (M,) where one of ``events`` holds, widened by one spacing of
    ``x`` either side; NaN elsewhere."""
    h = (x[-1] - x[0]) / (len(x) - 1) if len(x) > 1 else 0.0
    on = np.zeros(len(x), dtype=bool)
    for e in events:
        on |= (x >= e.start - h) & (x <= e.end + h)
    return np.where(on, 1.0, np.nan)


def display_errors(result) -> np.ndarray:
    """The tracking errors (N, 2) of a result as shown: position (mm), orientation (deg)."""
    return flagged_to_display(
        np.column_stack([result.position_error, result.orientation_error]), (False, True)
    )


def summary_table(result) -> str:
    """Markdown: the largest tracking errors, then every actuator's peak effort, its time and
    whether it saturated."""
    errors = display_errors(result)
    worst = np.argmax(errors, axis=0)
    peaks, at = result.peak_efforts, result.times[np.argmax(np.abs(result.efforts), axis=0)]
    saturated = {e.subject for e in result.events if e.kind == "saturation"}
    rows = [
        f"Largest tracking error: **{errors[worst[0], 0]:.4g} mm** at t = "
        f"{result.times[worst[0]]:.4g} s, **{errors[worst[1], 1]:.4g} deg** at t = "
        f"{result.times[worst[1]]:.4g} s; {len(result)} samples, {result.realtime_factor:.3g}x "
        "real time.",
        "",
        "| | peak effort | at t (s) | saturated |",
        "|---|---:|---:|:---:|",
    ]
    for k, name in enumerate(ACTUATOR_NAMES):
        unit = "N m" if k < 3 else "N"
        rows.append(
            f"| {name} | {peaks[k]:.4g} {unit} | {at[k]:.4g} | {'yes' if name in saturated else ''} |"
        )
    return "\n".join(rows)


def events_text(events) -> str:
    """Markdown list of the events' messages (as text), at most :data:`MAX_LISTED`."""
    if not events:
        return "No events: no saturation, singularity, limit or joint gap."
    lines = [f"- **{e.kind}**: {plain(e.message)}" for e in events[:MAX_LISTED]]
    if len(events) > MAX_LISTED:
        lines.append(f"- ... and {len(events) - MAX_LISTED} more")
    return f"**Events** ({len(events)}):\n\n" + "\n".join(lines)


class SimulationChartsView(View):
    """The summary, the events and the error, torque and force charts of the result shown."""

    def build(self) -> None:
        gui = self.gui
        self.summary = gui.add_markdown("")
        self.events = gui.add_markdown("")
        error_lines = [
            {"label": "position (mm)", "scale": "mm", "stroke": ERROR_COLORS[0], "width": 1.5},
            {"label": "orientation (deg)", "scale": "deg", "stroke": ERROR_COLORS[1], "width": 1.5},
        ]
        self.error_chart = _chart(
            gui,
            "Tracking error",
            error_lines,
            [_span(label, fill) for label, _, fill in SPANS],
            (
                {"scale": "mm", "label": "position (mm)"},
                {"scale": "deg", "label": "orientation (deg)", "side": 1, "grid": {"show": False}},
            ),
        )
        self.effort_charts = []
        for names, title, unit in (
            (ACTUATOR_NAMES[:3], "Motor torques (N m)", "N m"),
            (ACTUATOR_NAMES[3:], "Piston forces (N)", "N"),
        ):
            lines = [
                {"label": name, "scale": "y", "stroke": color, "width": 1.5}
                for name, color in zip(names, COLORS, strict=True)
            ]
            chart = _chart(
                gui,
                title,
                lines,
                [_span("saturated", SATURATED_FILL)],
                ({"scale": "y", "label": unit},),
            )
            self.effort_charts.append((chart, names))
        for handle in (self.error_chart, *(c for c, _ in self.effort_charts)):
            handle.visible = False
        self.on("simulation", self._on_simulation)

    def _on_simulation(self, change) -> None:
        if change.detail == "opened":
            self.redraw()

    def redraw(self) -> None:
        """Draw the result of the session's simulation playback."""
        result = self.state.simulation.result
        if result is None or not len(result):
            return
        x, *lines = chart_data(result.times, display_errors(result))
        spans = [
            span_series(x, [e for e in result.events if e.kind in kinds]) for _, kinds, _ in SPANS
        ]
        self.error_chart.data = (x, *lines, *spans)
        for k, (chart, names) in enumerate(self.effort_charts):
            x, *lines = chart_data(result.times, result.efforts[:, 3 * k : 3 * k + 3])
            saturated = [e for e in result.events if e.kind == "saturation" and e.subject in names]
            chart.data = (x, *lines, span_series(x, saturated))
        for handle in (self.error_chart, *(c for c, _ in self.effort_charts)):
            handle.visible = True
        self.summary.content = summary_table(result)
        self.events.content = events_text(result.events)
