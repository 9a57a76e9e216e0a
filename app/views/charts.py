"""uPlot charts of the six actuator values: motors (deg) on the left axis, pistons (mm) on
the right; and the recent history of a session's actuators."""

from __future__ import annotations

import time
from collections import deque

import numpy as np

from hybridpm.model.legs import ACTUATOR_NAMES
from hybridpm.model.units import ACTUATOR_ANGLES, actuators_to_display

from ..jobs import Coalescer

#: Line colours of motors 1-3 (blues) and pistons 1-3 (oranges).
COLORS = ("#1f4e9c", "#3b82f6", "#93c5fd", "#b45309", "#f97316", "#fdba74")
#: Seconds of history kept by :class:`ActuatorHistory`.
WINDOW = 20.0
#: Seconds between two redraws of a chart.
REDRAW = 0.2
#: Most points sent to the browser for one chart.
MAX_POINTS = 1000


def placeholder(n: int) -> tuple[np.ndarray, ...]:
    """Data for a chart of ``n`` arrays that has nothing to show yet: one blank point.

    A uPlot chart created with empty arrays draws nothing after later data updates in
    viser 1.1.1, so charts start with this instead.
    """
    return (np.zeros(1), *(np.full(1, np.nan) for _ in range(n - 1)))


def add_actuator_chart(gui, title: str, x_label: str):
    """A uPlot chart with one series per actuator and an empty x axis labelled ``x_label``."""
    series = [{"label": x_label}]
    for k, name in enumerate(ACTUATOR_NAMES):
        scale = "deg" if ACTUATOR_ANGLES[k] else "mm"
        series.append({"label": name, "scale": scale, "stroke": COLORS[k], "width": 1.5})
    return gui.add_uplot(
        data=placeholder(7),
        series=tuple(series),
        title=title,
        scales={"x": {"time": False}, "deg": {"auto": True}, "mm": {"auto": True}},
        axes=(
            {"label": x_label},
            {"scale": "deg", "label": "motors (deg)"},
            {"scale": "mm", "label": "pistons (mm)", "side": 1, "grid": {"show": False}},
        ),
        aspect=1.6,
    )


def chart_data(x: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, ...]:
    """Chart data (x, k series) from x (M,) and display values (M, k), thinned to at most
    :data:`MAX_POINTS` evenly spread points that keep the last one."""
    if len(x) > MAX_POINTS:
        keep = np.unique(np.linspace(0, len(x) - 1, MAX_POINTS).round().astype(int))
        x, values = x[keep], values[keep]
    return (np.asarray(x, dtype=float), *np.asarray(values, dtype=float).T)


class ActuatorHistory:
    """The actuator values of the last :data:`WINDOW` seconds of a session, redrawn at most
    every :data:`REDRAW` seconds.  Build it where the chart goes (e.g. inside a tab)."""

    def __init__(self, ctx):
        self.state = ctx.state
        self._t0 = time.monotonic()
        self.times: deque[float] = deque()
        self.values: deque[np.ndarray] = deque()
        self.chart = add_actuator_chart(
            ctx.surface.gui, f"Actuators over the last {WINDOW:g} s", "time (s)"
        )
        self._redraw = Coalescer(ctx.scheduler, ctx.state.owner, self.redraw, REDRAW)
        ctx.state.subscribe("pose", lambda _: self.add())
        self.add()

    def add(self) -> None:
        """Append the current actuator values and ask for a redraw."""
        now = time.monotonic() - self._t0
        self.times.append(now)
        self.values.append(actuators_to_display(self.state.actuators))
        while self.times and self.times[0] < now - WINDOW:
            self.times.popleft()
            self.values.popleft()
        self._redraw.request()

    def redraw(self) -> None:
        """Send the window to the browser, the last values held up to now."""
        now = time.monotonic() - self._t0
        x = np.append(np.fromiter(self.times, float, len(self.times)), now)
        values = np.vstack([*self.values, self.values[-1]])
        self.chart.data = chart_data(x, values)

    def flush(self) -> None:
        """Redraw now if a redraw is pending."""
        self._redraw.flush()
