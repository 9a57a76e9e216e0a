"""The Workspace tab's workspace and yaw range.

- *Compute workspace* finds the constant-orientation workspace of the current construction
  at the current orientation (:func:`hybridpm.analysis.workspace.constant_orientation_workspace`)
  in a background job with a progress bar, and draws it under ``/workspace``: a
  semi-transparent surface through the boundary of the reachable grid nodes and a point
  cloud of those boundary nodes (every one of them passes the limit checks); *Save surface
  (STL)* downloads the surface drawn, in mm.
- The yaw range reachable with roll = pitch = 0 at the current position
  (:func:`hybridpm.analysis.orientation.yaw_range`), recomputed in the background when the
  position or the construction moves.
"""

from __future__ import annotations

import math
import time

import numpy as np
import viser

from hybridpm.analysis.limits import LEG_RADIUS_PER_STROKE
from hybridpm.analysis.orientation import YawRange, yaw_range
from hybridpm.analysis.workspace import PositionWorkspace, constant_orientation_workspace
from hybridpm.analysis.workspace_surface import boundary_nodes, workspace_surface
from hybridpm.io.meshfile import mesh_bytes
from hybridpm.model.design import Design

from ..jobs import Coalescer, Job
from .base import View

RESOLUTIONS = ("24", "32", "48", "64", "96", "128")
DEFAULT_RESOLUTION = "48"
DRAW_MODES = ("Surface and points", "Surface", "Points")
SURFACE_COLOR = (56, 132, 220)
SURFACE_OPACITY = 0.3
#: Point size of the boundary nodes, as a fraction of the smallest grid spacing.
POINT_SIZE = 0.35
#: Point colours from the lowest to the highest boundary node.
LOW_COLOR, HIGH_COLOR = np.array([37, 99, 235]), np.array([234, 88, 12])
#: Share of the progress bar for the grid; refinement, error estimate and bounds follow.
GRID_SHARE = 90.0
#: Seconds between two yaw-range computations (each some 30 to 60 ms of a core).
YAW_INTERVAL = 0.3
#: Precision of each end of the live yaw range, in halvings of a scan step: 2 pi / 720 /
#: 2^24, about 3e-8 deg, far below the 0.01 deg shown, in 8 rounds of narrowing instead of
#: the 14 of the core's default 40 (the scan runs in the background every YAW_INTERVAL
#: while the position moves).
YAW_STEPS = 24
#: Cubic millimetres per cubic metre.
MM3_PER_M3 = 1e9
#: The file the workspace's surface downloads as (binary STL, in mm).
SURFACE_FILE = "workspace.stl"
INTRO = (
    "Positions the platform can reach with the orientation of the *Pose* tab: actuator "
    "and joint limits, and legs as cylinders of radius stroke/"
    f"{1 / LEG_RADIUS_PER_STROKE:g} that must not touch."
)


class WorkspaceResult:
    """A computed workspace and what is drawn of it.

    Attributes
    ----------
    design : Design
    workspace : PositionWorkspace
    vertices, faces : arrays (V, 3), (F, 3)
        The surface (:func:`~hybridpm.analysis.workspace_surface.workspace_surface`); empty
        for an empty workspace.
    points : array (M, 3)
        The boundary grid nodes (:func:`~hybridpm.analysis.workspace_surface.boundary_nodes`),
        all reachable.
    seconds : float
        Computing time.
    """

    def __init__(self, design: Design, workspace: PositionWorkspace, seconds: float):
        self.design, self.workspace, self.seconds = design, workspace, seconds
        ws = workspace
        idx = np.nonzero(boundary_nodes(ws.inside))
        self.points = np.stack([ws.axes[k][idx[k]] for k in range(3)], axis=1)
        self.vertices, self.faces = workspace_surface(ws)


def degrees_text(rpy) -> str:
    r, p, y = np.degrees(rpy)
    return f"roll {r:.1f}°, pitch {p:.1f}°, yaw {y:.1f}°"


def describe_workspace(result: WorkspaceResult) -> str:
    """The result text: volume (m³ and mm³) with its error estimate, bounds, grid."""
    ws = result.workspace
    n = len(ws.axes[0])
    grid = (
        f"**Grid**: {n}³ nodes, {int(ws.inside.sum()):,} reachable; {degrees_text(ws.orientation)};"
        f" {result.seconds:.2f} s"
    )
    if not ws.inside.any():
        return f"**Volume**: 0 — no position is reachable with this orientation.  \n{grid}"
    v, e = ws.volume, ws.volume_error
    lines = [
        f"**Volume**: {v / MM3_PER_M3:.4g} m³ ± {e / MM3_PER_M3:.2g} m³ ({v:.4g} ± {e:.2g} mm³)",
        "**Bounds** (mm): "
        + ", ".join(
            f"{axis} {lo:.1f} .. {hi:.1f}" for axis, (lo, hi) in zip("xyz", ws.bounds, strict=True)
        ),
        grid,
    ]
    return "  \n".join(lines)


def describe_yaw(position: np.ndarray, yr: YawRange) -> str:
    """The yaw-range readout for ``position`` (mm)."""
    where = "(" + ", ".join(f"{c:.1f}" for c in position) + ") mm"
    if yr.full:
        return f"**Yaw range** at {where}, roll = pitch = 0: the full turn"
    if math.isnan(yr.low):
        return f"**Yaw range** at {where}: yaw 0 itself is out of limits with roll = pitch = 0"
    low, high = math.degrees(yr.low), math.degrees(yr.high)
    return (
        f"**Yaw range** at {where}, roll = pitch = 0: {low:.2f}° .. {high:.2f}° "
        f"(span {high - low:.2f}°)"
    )


class WorkspaceView(View):
    """``Constant-orientation workspace``: resolution, show and draw choices, automatic
    recomputation, ``Compute workspace`` with progress, the result and an out-of-date note.

    Attributes
    ----------
    result : WorkspaceResult or None
        The workspace drawn.
    """

    title = "Workspace"
    icon = viser.Icon.BOX

    def build(self) -> None:
        gui = self.gui
        self.result: WorkspaceResult | None = None
        self._last_design = self.state.design
        with gui.add_folder("Constant-orientation workspace"):
            gui.add_markdown(INTRO)
            self.resolution = gui.add_dropdown(
                "Resolution",
                RESOLUTIONS,
                initial_value=DEFAULT_RESOLUTION,
                hint="grid nodes per axis (the grid has this number cubed)",
            )
            self.show = gui.add_checkbox("Show workspace", True)
            self.bind.on_change(self.show, self._apply_visibility)
            self.draw_as = gui.add_dropdown("Draw as", DRAW_MODES, initial_value=DRAW_MODES[0])
            self.bind.on_change(self.draw_as, self._apply_visibility)
            self.auto = gui.add_checkbox(
                "Recompute on construction change",
                False,
                hint="compute again when the radii or the stroke change",
            )
            self.bind.on_change(self.auto, self._on_auto)
            self.compute_button = gui.add_button("Compute workspace", icon=viser.Icon.BOX)
            self.bind.on_click(self.compute_button, self.compute)
            self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
            self.summary = gui.add_markdown("")
            self.stale = gui.add_markdown("")
            self.save_button = gui.add_button(
                "Save surface (STL)",
                icon=viser.Icon.DOWNLOAD,
                disabled=True,
                hint="the surface drawn, in mm, for CAD and mesh tools",
            )
            self.bind.on_click(self.save_button, self.save_surface)
        self.frame = self.scene.add_frame("/workspace", show_axes=False)
        self.surface = self.cloud = None
        self.job = Job(
            self.ctx.scheduler,
            self.state.owner,
            _compute,
            self._publish,
            self._failed,
            on_progress=self._on_progress,
            name="workspace",
        )
        self.on("pose", lambda _: self._show_stale())
        self.on("design", lambda _: self._on_design())

    def _on_design(self) -> None:
        if self.auto.value and self.state.design != self._last_design:
            self.compute(quiet=True)
        self._last_design = self.state.design
        self._show_stale()

    def _show_stale(self) -> None:
        r, state = self.result, self.state
        note = ""
        if r is not None and r.design != state.design:
            note = "*Out of date*: the construction changed since this workspace was computed."
        elif r is not None and not np.array_equal(r.workspace.orientation, state.pose[3:]):
            note = "*Out of date*: the orientation changed since this workspace was computed."
        self.stale.content = note

    def compute(self, quiet: bool = False) -> bool:
        """Start computing the workspace of the current construction and orientation.

        False (and a log line unless ``quiet``) while a computation is still running.
        """
        state = self.state
        if self.job.busy and not quiet:
            state.say("Workspace: a computation is already running")
            return False
        n = int(self.resolution.value)
        self.compute_button.disabled = True
        self.progress.value = 0.0
        self.progress.animated = True
        self.progress.visible = True
        state.say(f"Workspace: computing at {n}³ grid nodes, {degrees_text(state.pose[3:])}")
        self.job.start(state.design, state.pose[3:].copy(), n)
        return True

    def _on_progress(self, fraction: float) -> None:
        self.progress.value = GRID_SHARE * fraction

    def _publish(self, args, result: WorkspaceResult) -> None:
        self.result = result
        self.state.set_workspace(result.design, result.workspace)
        self._draw(result)
        self.summary.content = describe_workspace(result)
        self._show_stale()
        self.progress.value = 100.0
        self.progress.animated = False
        self.compute_button.disabled = False
        self.save_button.disabled = not len(result.faces)
        ws = result.workspace
        self.state.say(
            f"Workspace: volume {ws.volume / MM3_PER_M3:.4g} m³ ± {ws.volume_error / MM3_PER_M3:.2g}"
            f" m³ ({len(ws.axes[0])}³ grid, {result.seconds:.2f} s)"
        )

    def _failed(self, args, exc: Exception) -> None:
        self.progress.visible = False
        self.compute_button.disabled = False
        self.state.warn("Workspace not computed", str(exc))

    def save_surface(self) -> None:
        """Download the drawn workspace's surface as :data:`SURFACE_FILE`."""
        r = self.result
        if r is None or not len(r.faces):
            self.state.warn("No surface to save", "compute a workspace that is not empty first")
            return
        self.ctx.surface.download(SURFACE_FILE, mesh_bytes(r.vertices, r.faces, "stl"))
        self.state.say(f"Workspace surface saved to: {SURFACE_FILE} ({len(r.faces):,} triangles)")

    def _draw(self, result: WorkspaceResult) -> None:
        """Replace the drawn surface and points (none for an empty workspace)."""
        for node in (self.surface, self.cloud):
            if node is not None:
                node.remove()
        self.surface = self.cloud = None
        if not len(result.points):
            return
        self.surface = self.scene.add_mesh_simple(
            "/workspace/surface",
            result.vertices.astype(np.float32),
            result.faces.astype(np.uint32),
            color=SURFACE_COLOR,
            opacity=SURFACE_OPACITY,
            side="double",
            cast_shadow=False,
            receive_shadow=False,
        )
        z = result.points[:, 2]
        span = np.ptp(z)
        t = (z - z.min()) / span if span > 0 else np.zeros_like(z)
        colors = (LOW_COLOR + t[:, None] * (HIGH_COLOR - LOW_COLOR)).astype(np.uint8)
        self.cloud = self.scene.add_point_cloud(
            "/workspace/points",
            result.points.astype(np.float32),
            colors,
            point_size=POINT_SIZE * float(np.min(result.workspace.cell)),
            point_shape="circle",
            precision="float32",
        )
        self._apply_visibility()

    def _apply_visibility(self) -> None:
        self.frame.visible = bool(self.show.value)
        mode = self.draw_as.value
        if self.surface is not None:
            self.surface.visible = mode != "Points"
            self.cloud.visible = mode != "Surface"

    def _on_auto(self) -> None:
        if self.auto.value and self.result is not None and self.result.design != self.state.design:
            self.compute(quiet=True)


def _compute(design: Design, rpy: np.ndarray, n: int, progress) -> WorkspaceResult:
    start = time.perf_counter()
    ws = constant_orientation_workspace(design, rpy, n, progress=progress)
    return WorkspaceResult(design, ws, time.perf_counter() - start)


class YawRangeView(View):
    """``Yaw range``: at the current position, recomputed in the background at most every
    :data:`YAW_INTERVAL` when the position or the construction moved.

    Attributes
    ----------
    yaw : tuple (position (3,), YawRange) or None
        The yaw range shown and where it was computed.
    """

    def build(self) -> None:
        with self.gui.add_folder("Yaw range"):
            self.text = self.gui.add_markdown("")
        self.yaw: tuple[np.ndarray, YawRange] | None = None
        self._key: tuple | None = None
        self.job = Job(
            self.ctx.scheduler,
            self.state.owner,
            _yaw,
            self._publish,
            self._failed,
            name="yaw-range",
        )
        self._requests = Coalescer(
            self.ctx.scheduler, self.state.owner, self._request, YAW_INTERVAL
        )
        self.on("settled", lambda _: self._requests.request())
        self._request()

    def _request(self) -> None:
        state = self.state
        key = (state.design, tuple(state.pose[:3]))
        if key != self._key:
            self._key = key
            self.job.start(state.design, state.pose[:3].copy())

    def _publish(self, args, yr: YawRange) -> None:
        position = args[1]
        self.yaw = (position, yr)
        self.text.content = describe_yaw(position, yr)

    def _failed(self, args, exc: Exception) -> None:
        self.yaw = None
        self.text.content = f"**Yaw range** not computed: {exc}"


def _yaw(design: Design, position: np.ndarray, progress) -> YawRange:
    return yaw_range(design, position, steps=YAW_STEPS)
