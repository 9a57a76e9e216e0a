"""The stiffness map of the Workspace tab: the slice of the computed workspace at the
platform's height, as a grid of points coloured by the weakest translational stiffness.

The workspace comes from the session (:meth:`SessionState.set_workspace`, which the
workspace view calls); the map is the core's
(:func:`hybridpm.analysis.stiffness_views.stiffness_map`, unloaded, with the Stiffness
tab's actuator stiffnesses) on the workspace's x and y grid at the platform's z and the
workspace's orientation.  It is computed in a background job with progress, again when
the platform's height, the actuator stiffnesses or the workspace change; a new workspace
cancels the map of the old one.
"""

from __future__ import annotations

import time

import numpy as np

from hybridpm.analysis.elastic import ActuatorStiffness
from hybridpm.analysis.stiffness_views import StiffnessMap, stiffness_map
from hybridpm.analysis.workspace import PositionWorkspace
from hybridpm.model.design import Design

from ..jobs import Job
from .base import View
from .stiffness import si_text
from .workspace import degrees_text

#: Colours of the weakest and the stiffest node; between them linear in log(stiffness).
WEAK_COLOR, STIFF_COLOR = np.array([220, 38, 38]), np.array([37, 99, 235])
#: Point size as a fraction of the grid spacing: the slice reads as a coloured sheet.
MAP_POINT_SIZE = 0.8
#: Parts of the slice computed one after the other, for the progress bar.
MAP_PARTS = 8
#: Smallest stiffness on the colour scale, as a fraction of the largest (a node exactly
#: at a first-kind singularity has none).
LOG_FLOOR = 1e-12


def slice_map(
    design: Design, actuators: ActuatorStiffness, ws: PositionWorkspace, z: float, progress
) -> StiffnessMap:
    """The core's stiffness map on the workspace's x and y grid at height ``z`` (design
    unit) and its orientation, in :data:`MAP_PARTS` parts along x with ``progress``."""
    axes = (ws.axes[0], ws.axes[1], np.array([float(z)]))
    parts = np.array_split(np.arange(len(axes[0])), min(MAP_PARTS, len(axes[0])))
    maps = []
    for k, rows in enumerate(parts):
        progress(k, len(parts))
        maps.append(
            stiffness_map(design, actuators, (axes[0][rows], axes[1], axes[2]), ws.orientation)
        )
    progress(len(parts), len(parts))
    fields = (
        np.concatenate([getattr(m, f) for m in maps])
        for f in ("reachable", "translational", "rotational")
    )
    return StiffnessMap(axes, ws.orientation, *fields)


def map_colors(values: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Colours (M, 3) uint8 of stiffnesses (M,) >= 0 from :data:`WEAK_COLOR` at the
    weakest to :data:`STIFF_COLOR` at the stiffest, linear in their logarithm; with the
    weakest and the stiffest value."""
    low, high = float(values.min()), float(values.max())
    logs = np.log(np.maximum(values, LOG_FLOOR * high))
    span = logs.max() - logs.min()
    t = (logs - logs.min()) / span if span > 0 else np.zeros_like(logs)
    colors = np.rint(WEAK_COLOR + t[:, None] * (STIFF_COLOR - WEAK_COLOR)).astype(np.uint8)
    return colors, low, high


class StiffnessMapView(View):
    """``Stiffness map``: the toggle, a progress bar and the colour legend.

    Attributes
    ----------
    map : StiffnessMap or None
        The map drawn.
    source : PositionWorkspace or None
        The workspace it was computed for.
    """

    def build(self) -> None:
        gui = self.gui
        self.map: StiffnessMap | None = None
        self.source: PositionWorkspace | None = None
        self._wanted: tuple | None = None
        with gui.add_folder("Stiffness map"):
            self.toggle = gui.add_checkbox(
                "Stiffness map",
                False,
                hint="colour the workspace's slice at the platform's height by the weakest "
                "translational stiffness (unloaded, the Stiffness tab's actuators)",
            )
            self.bind.on_change(self.toggle, self._on_toggle)
            self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
            self.legend = gui.add_markdown("")
        self.cloud = None
        self.job = Job(
            self.ctx.scheduler,
            self.state.owner,
            _compute,
            self._publish,
            self._failed,
            on_progress=self._on_progress,
            name="stiffness-map",
        )
        self.on("workspace", lambda _: self._on_workspace())
        self.on("stiffness", lambda _: self.request())
        self.on("settled", lambda _: self.request())

    def _on_toggle(self) -> None:
        if self.toggle.value:
            self.request()
            return
        self.job.cancel()
        self._wanted = None
        self._clear()
        self.progress.visible = False
        self.legend.content = ""

    def _on_workspace(self) -> None:
        # The old workspace's map goes at once; a running computation for it is superseded.
        self.job.cancel()
        self._wanted = None
        self._clear()
        self.request()

    def request(self) -> None:
        """Start the map of the current workspace at the platform's height, unless it is
        off, shown or on its way already."""
        state = self.state
        if not self.toggle.value:
            return
        ws = state.workspace
        if ws is None:
            self.legend.content = "Compute a workspace first: the map is its slice."
            return
        z, inputs = float(state.pose[2]), state.stiffness
        wanted = self._wanted
        if wanted is not None and wanted[0] is ws and wanted[1] == z and wanted[2] is inputs:
            return
        self._wanted = (ws, z, inputs)
        self.progress.value = 0.0
        self.progress.animated = True
        self.progress.visible = True
        self.job.start(state.workspace_design, inputs.actuators, ws, z)

    def _on_progress(self, fraction: float) -> None:
        self.progress.value = 100.0 * fraction

    def _publish(self, args, result) -> None:
        m, seconds = result
        self._clear()
        self.map, self.source = m, args[2]
        self.progress.value = 100.0
        self.progress.animated = False
        self._draw(m, args[2])
        self.legend.content = describe_map(m, seconds)

    def _failed(self, args, exc: Exception) -> None:
        self.progress.visible = False
        self._wanted = None
        self.legend.content = f"**Stiffness map** not computed: {exc}"
        self.state.warn("Stiffness map not computed", str(exc))

    def _clear(self) -> None:
        if self.cloud is not None:
            self.cloud.remove()
        self.cloud = None
        self.map = self.source = None

    def _draw(self, m: StiffnessMap, ws: PositionWorkspace) -> None:
        points, values = map_nodes(m)
        if not len(values):
            return
        colors, _, _ = map_colors(values)
        self.cloud = self.scene.add_point_cloud(
            "/stiffness_map/points",
            points.astype(np.float32),
            colors,
            point_size=MAP_POINT_SIZE * float(np.min(ws.cell[:2])),
            point_shape="square",
            precision="float32",
        )


def map_nodes(m: StiffnessMap) -> tuple[np.ndarray, np.ndarray]:
    """The positions (M, 3) and weakest translational stiffnesses (M,) of the map's nodes
    where it is defined (reachable and not singular)."""
    values = m.translational
    idx = np.nonzero(np.isfinite(values))
    points = np.stack([m.axes[k][idx[k]] for k in range(3)], axis=1)
    return points, values[idx]


def describe_map(m: StiffnessMap, seconds: float) -> str:
    """The legend: the colours' values, where the weakest node is, the slice."""
    points, values = map_nodes(m)
    where = f"z = {m.axes[2][0]:.1f} mm, {degrees_text(m.orientation)}"
    if not len(values):
        return f"**Stiffness map**: no reachable position in the slice at {where}."
    _, low, high = map_colors(values)
    x, y, _ = points[int(np.argmin(values))]
    undefined = int(m.reachable.sum()) - len(values)
    lines = [
        f"**Weakest translational stiffness** (unloaded, log scale): **red** "
        f"{si_text(low, 'N/m')} (at x = {x:.1f}, y = {y:.1f} mm) to **blue** "
        f"{si_text(high, 'N/m')}",
        f"Slice at {where}: {len(values):,} nodes, {seconds:.2f} s"
        + (f"; {undefined:,} singular nodes not drawn" if undefined else ""),
    ]
    return "  \n".join(lines)


def _compute(design, actuators, ws, z, progress):
    start = time.perf_counter()
    m = slice_map(design, actuators, ws, z, progress)
    return m, time.perf_counter() - start
