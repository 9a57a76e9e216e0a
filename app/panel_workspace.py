"""The Workspace tab: what the platform can reach, how accurately, and the thesis's
figures 4.17 and 4.18 (issue 5).

- *Compute workspace* finds the constant-orientation workspace of the current construction
  at the current orientation (:func:`hybridpm.workspace.constant_orientation_workspace`) on
  a background thread, with a progress bar, and draws it under ``/workspace``: a
  semi-transparent surface through the boundary of the reachable grid nodes and a point
  cloud of those boundary nodes (every one of them passes the limit checks).
- The accuracy ellipsoid: the 1-sigma position error of the platform for the given motor
  and piston sigmas (:func:`hybridpm.workspace.error_ellipsoid`), drawn enlarged at the
  platform centre, with the worst-case errors; live at every pose change or on demand.
- The yaw range reachable with roll = pitch = 0 at the current position
  (:func:`hybridpm.workspace.yaw_range`), computed off the session lock.
- Motor angles and piston lengths against the roll angle and against z by the inverse
  kinematics, as the thesis's figures 4.17 and 4.18.
"""

from __future__ import annotations

import itertools
import math
import threading
import time
from collections.abc import Callable

import numpy as np
import viser
from viser.transforms import SO3

from hybridpm import Design, inverse_kinematics
from hybridpm.analysis.accuracy import DEFAULT_PISTON_SIGMA, ErrorEllipsoid, error_ellipsoid
from hybridpm.analysis.limits import LEG_RADIUS_PER_STROKE
from hybridpm.analysis.orientation import YawRange, yaw_range
from hybridpm.analysis.workspace import PositionWorkspace, constant_orientation_workspace
from hybridpm.model import meshes

from .history_plot import add_actuator_chart, chart_data, display_actuators
from .throttle import Throttle

RESOLUTIONS = ("24", "32", "48", "64", "96", "128")
DEFAULT_RESOLUTION = "48"
DRAW_MODES = ("Surface and points", "Surface", "Points")
SURFACE_COLOR = (56, 132, 220)
SURFACE_OPACITY = 0.3
ELLIPSOID_COLOR = (190, 60, 220)
ELLIPSOID_OPACITY = 0.6
#: Point size of the boundary nodes, as a fraction of the smallest grid spacing.
POINT_SIZE = 0.35
#: Point colours from the lowest to the highest boundary node.
LOW_COLOR, HIGH_COLOR = np.array([37, 99, 235]), np.array([234, 88, 12])
#: Share of the progress bar for the grid; refinement, error estimate and bounds follow.
GRID_SHARE = 90.0
#: Default 1-sigma motor error (deg); the piston default is the core's (mm).
DEFAULT_MOTOR_SIGMA_DEG = 0.01
#: Largest semi-axis of the drawn ellipsoid, as a fraction of the inner radius: big enough
#: to stand out of the platform plate, under which a flat ellipsoid would hide.
ELLIPSOID_SIZE = 0.5
#: Samples of the roll and z plots, and their default ranges (deg; fractions of the stroke).
PLOT_SAMPLES = 181
ROLL_RANGE = (-45.0, 45.0)
Z_RANGE = (0.5, 1.5)
#: Names and units of the plot ranges in messages.
RANGE_NAMES = {"roll": ("Roll range", "deg"), "z": ("z range", "mm")}
#: Seconds between two redraws of the plots.
REDRAW = 0.2
#: Seconds between two yaw-range computations (each some 30 to 60 ms of a core).
YAW_INTERVAL = 0.3
#: Cubic millimetres per cubic metre.
MM3_PER_M3 = 1e9
INTRO = (
    "Positions the platform can reach with the orientation of the *Pose* tab: actuator "
    "and joint limits, and legs as cylinders of radius stroke/"
    f"{1 / LEG_RADIUS_PER_STROKE:g} that must not touch."
)

# The 12 edges of a grid cell as pairs of its 8 corners (corner c at offset _CORNERS[c]).
_CORNERS = np.array(list(itertools.product((0, 1), repeat=3)))
_EDGES = np.array(
    [
        (a, b)
        for a in range(8)
        for b in range(a + 1, 8)
        if np.abs(_CORNERS[a] - _CORNERS[b]).sum() == 1
    ]
)
_EDGE_MIDPOINTS = 0.5 * (_CORNERS[_EDGES[:, 0]] + _CORNERS[_EDGES[:, 1]])


def boundary_surface(inside: np.ndarray, axes: tuple) -> tuple[np.ndarray, np.ndarray]:
    """A closed, outward-oriented triangle surface around the True nodes of a grid.

    Naive surface nets: one vertex in every cell whose corners differ, at the mean of the
    midpoints of its edges that cross the boundary, and one quad across every grid edge
    that does.  Nodes beyond the grid count as outside, so the surface always closes.

    Parameters
    ----------
    inside : array (n0, n1, n2) of bool
    axes : tuple of three arrays (n0,), (n1,), (n2,)
        Equally spaced node coordinates along x, y and z (at least two each).

    Returns
    -------
    vertices : array (V, 3)
    faces : array (F, 3) of int
        Counter-clockwise seen from outside.
    """
    h = np.array([a[1] - a[0] for a in axes])
    origin = np.array([a[0] for a in axes]) - h  # node 0 of the padded grid
    pad = np.pad(inside, 1)
    m = np.array(inside.shape) + 1  # cells of the padded grid
    corners = np.stack([pad[i : i + m[0], j : j + m[1], k : k + m[2]] for i, j, k in _CORNERS])
    crossing = corners[_EDGES[:, 0]] != corners[_EDGES[:, 1]]  # (12, cells)
    count = crossing.sum(axis=0)
    cells = np.nonzero(count)
    offset = crossing[:, cells[0], cells[1], cells[2]].T @ _EDGE_MIDPOINTS
    offset /= count[cells][:, None]
    vertices = origin + (np.stack(cells, axis=1) + offset) * h
    ids = np.full(tuple(m), -1)
    ids[cells] = np.arange(len(cells[0]))
    quads = []
    for k in range(3):
        k1, k2 = (k + 1) % 3, (k + 2) % 3
        lo, hi = [slice(None)] * 3, [slice(None)] * 3
        lo[k], hi[k] = slice(0, -1), slice(1, None)
        below = pad[tuple(lo)]
        p = np.nonzero(below != pad[tuple(hi)])
        # The four cells around the grid edge from node p along axis k, counter-clockwise
        # about +e_k; reversed where the inside is on the far side.
        quad = []
        for d1, d2 in ((1, 1), (0, 1), (0, 0), (1, 0)):
            c = list(p)
            c[k1], c[k2] = p[k1] - d1, p[k2] - d2
            quad.append(ids[tuple(c)])
        quad = np.stack(quad, axis=1)
        inward = ~below[p]
        quad[inward] = quad[inward, ::-1]
        quads.append(quad)
    q = np.concatenate(quads)
    return vertices, np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])


def boundary_nodes(inside: np.ndarray) -> np.ndarray:
    """True at the True nodes of a grid with a False (or off-grid) face neighbour."""
    pad = np.pad(inside, 1)
    interior = inside.copy()
    for k in range(3):
        for shift in (0, 2):
            window = [slice(1, -1)] * 3
            window[k] = slice(shift, shift + inside.shape[k])
            interior &= pad[tuple(window)]
    return inside & ~interior


def exaggeration(largest: float, target: float) -> float:
    """The largest factor of the 1-2-5 series (..., 0.5, 1, 2, 5, 10, ...) that keeps
    ``factor * largest`` at or below ``target`` (both positive)."""
    raw = target / largest
    decade = 10.0 ** math.floor(math.log10(raw))
    return next(m * decade for m in (5.0, 2.0, 1.0) if m * decade <= raw * (1 + 1e-12))


class LatestOnly:
    """Runs ``compute(*args)`` on a thread of its own, for the latest request only.

    A request made while a computation runs replaces any request still waiting; when the
    computation ends, ``publish(args, result)`` runs holding ``lock`` (unless ``closed()``),
    and then the waiting request, if any.  An exception in ``compute`` is passed to
    ``fail(args, exc)`` under the lock instead.
    """

    def __init__(
        self,
        compute: Callable,
        publish: Callable,
        fail: Callable,
        lock: threading.RLock,
        closed: Callable[[], bool],
        name: str,
    ):
        self._compute, self._publish, self._fail = compute, publish, fail
        self._lock, self._closed, self._name = lock, closed, name
        self._guard = threading.Lock()
        self._pending: tuple | None = None
        self._thread: threading.Thread | None = None

    @property
    def busy(self) -> bool:
        """True from a request until its result (and any later one) is published."""
        with self._guard:
            return self._thread is not None

    @property
    def waiting(self) -> bool:
        """True while a request waits for the running computation to end."""
        with self._guard:
            return self._pending is not None

    def request(self, *args) -> None:
        """Ask for ``compute(*args)``; returns at once."""
        with self._guard:
            self._pending = args
            if self._thread is None:
                self._thread = threading.Thread(target=self._drain, name=self._name, daemon=True)
                self._thread.start()

    def _drain(self) -> None:
        while True:
            with self._guard:
                args, self._pending = self._pending, None
                if args is None or self._closed():
                    self._thread = None
                    return
            try:
                result = self._compute(*args)
            except Exception as exc:  # shown to the user; the thread must go on
                with self._lock:
                    if not self._closed():
                        self._fail(args, exc)
                continue
            with self._lock:
                if not self._closed():
                    self._publish(args, result)


class WorkspaceResult:
    """A computed workspace and what is drawn of it.

    Attributes
    ----------
    design : Design
    workspace : PositionWorkspace
    vertices, faces : arrays (V, 3), (F, 3)
        The surface (:func:`boundary_surface`); empty for an empty workspace.
    points : array (M, 3)
        The boundary grid nodes (:func:`boundary_nodes`), all reachable.
    seconds : float
        Computing time.
    """

    def __init__(self, design: Design, workspace: PositionWorkspace, seconds: float):
        self.design, self.workspace, self.seconds = design, workspace, seconds
        ws = workspace
        edge = boundary_nodes(ws.inside)
        idx = np.nonzero(edge)
        self.points = np.stack([ws.axes[k][idx[k]] for k in range(3)], axis=1)
        if len(self.points):
            self.vertices, self.faces = boundary_surface(ws.inside, ws.axes)
        else:
            self.vertices, self.faces = np.zeros((0, 3)), np.zeros((0, 3), dtype=int)


def _degrees_text(rpy) -> str:
    r, p, y = np.degrees(rpy)
    return f"roll {r:.1f}°, pitch {p:.1f}°, yaw {y:.1f}°"


def describe_workspace(result: WorkspaceResult) -> str:
    """The result text: volume (m³ and mm³) with its error estimate, bounds, grid."""
    ws = result.workspace
    n = len(ws.axes[0])
    grid = (
        f"**Grid**: {n}³ nodes, {int(ws.inside.sum()):,} reachable; {_degrees_text(ws.orientation)};"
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


def describe_accuracy(e: ErrorEllipsoid, factor: float | None) -> str:
    """The accuracy text: 1-sigma semi-axes, worst cases and the drawing's enlargement."""
    pos = ", ".join(f"{a:.3g}" for a in e.position_axes)
    ori = ", ".join(f"{math.degrees(a):.3g}" for a in e.orientation_axes)
    drawn = f"drawn enlarged {factor:g}×" if factor is not None else "zero: nothing to draw"
    return "  \n".join(
        [
            f"**Worst-case error**: position {e.position_worst:.4g} mm, orientation "
            f"{math.degrees(e.orientation_worst):.4g}°",
            f"**1-sigma semi-axes**: position {pos} mm; orientation {ori}°",
            f"**Ellipsoid** (1-sigma position error): {drawn}",
        ]
    )


def _sigma(label: str, value: float, unit: str) -> float:
    s = float(value)
    if not (math.isfinite(s) and s >= 0.0):
        raise ValueError(f"{label} must be a finite number >= 0 {unit}, got {s:g}")
    return s


def _range(label: str, unit: str, pair) -> tuple[float, float]:
    lo, hi = (float(v) for v in pair)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(
            f"{label} must be two finite numbers, from < to ({unit}), got {lo:g}, {hi:g}"
        )
    return lo, hi


class WorkspacePanel:
    """State and GUI of the Workspace tab of one session.

    Attributes
    ----------
    result : WorkspaceResult or None
        The workspace drawn.
    ellipsoid : ErrorEllipsoid or None
        The accuracy at the pose of the last ellipsoid update (None at a singular pose).
    factor : float or None
        The enlargement of the drawn ellipsoid (None when nothing is drawn).
    yaw : tuple (position (3,), YawRange) or None
        The yaw range shown and where it was computed.
    sigmas : tuple (float, float)
        The accepted motor (deg) and piston (mm) sigmas.
    """

    def __init__(self, session):
        self.session = session
        self.result: WorkspaceResult | None = None
        self.ellipsoid: ErrorEllipsoid | None = None
        self.factor: float | None = None
        self.yaw: tuple[np.ndarray, YawRange] | None = None
        self.sigmas = (DEFAULT_MOTOR_SIGMA_DEG, DEFAULT_PISTON_SIGMA)
        self._last_design = session.design
        self._yaw_key: tuple | None = None
        self._plot_key: tuple | None = None
        s = session.design.stroke
        self._ranges = {"roll": ROLL_RANGE, "z": (Z_RANGE[0] * s, Z_RANGE[1] * s)}

        def closed() -> bool:
            return session.closed

        self.job = LatestOnly(
            self._compute, self._publish, self._job_failed, session.lock, closed, "workspace"
        )
        self.yaw_job = LatestOnly(
            yaw_range, self._publish_yaw, self._yaw_failed, session.lock, closed, "yaw-range"
        )
        gui, scene = session.client.gui, session.client.scene
        with session.tabs.add_tab("Workspace", viser.Icon.BOX):
            with gui.add_folder("Constant-orientation workspace"):
                gui.add_markdown(INTRO)
                self.resolution = gui.add_dropdown(
                    "Resolution",
                    RESOLUTIONS,
                    initial_value=DEFAULT_RESOLUTION,
                    hint="grid nodes per axis (the grid has this number cubed)",
                )
                self.show = gui.add_checkbox("Show workspace", True)
                self.show.on_update(lambda _: self._on_show())
                self.draw_as = gui.add_dropdown("Draw as", DRAW_MODES, initial_value=DRAW_MODES[0])
                self.draw_as.on_update(lambda _: self._on_show())
                self.auto = gui.add_checkbox(
                    "Recompute on construction change",
                    False,
                    hint="compute again when the radii or the stroke change",
                )
                self.auto.on_update(lambda _: self._on_auto())
                self.compute_button = gui.add_button("Compute workspace", icon=viser.Icon.BOX)
                self.compute_button.on_click(lambda _: self.compute())
                self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
                self.summary = gui.add_markdown("")
                self.stale = gui.add_markdown("")
            with gui.add_folder("Accuracy at the platform"):
                self.motor_sigma = gui.add_number(
                    "Motor sigma (deg)",
                    self.sigmas[0],
                    step=0.001,
                    hint="1-sigma error of each motor angle (>= 0)",
                )
                self.piston_sigma = gui.add_number(
                    "Piston sigma (mm)",
                    self.sigmas[1],
                    step=0.001,
                    hint="1-sigma error of each piston length (>= 0)",
                )
                for handle in (self.motor_sigma, self.piston_sigma):
                    handle.on_update(lambda _: self._on_sigma())
                self.live = gui.add_checkbox(
                    "Update live", True, hint="recompute the ellipsoid at every pose change"
                )
                self.live.on_update(lambda _: self._on_live())
                self.show_ellipsoid = gui.add_checkbox("Show ellipsoid", True)
                self.show_ellipsoid.on_update(lambda _: self._on_show_ellipsoid())
                self.accuracy_button = gui.add_button("Update ellipsoid", icon=viser.Icon.REFRESH)
                self.accuracy_button.on_click(lambda _: self.update_accuracy())
                self.accuracy_text = gui.add_markdown("")
            with gui.add_folder("Yaw range"):
                self.yaw_text = gui.add_markdown("")
            with gui.add_folder("Actuators against roll and z (thesis figures 4.17, 4.18)"):
                self.range_inputs = {
                    "roll": gui.add_vector2(
                        "Roll range (deg)",
                        self._ranges["roll"],
                        step=0.1,
                        hint="roll swept at the current position, pitch and yaw",
                    ),
                    "z": gui.add_vector2(
                        "z range (mm)",
                        self._ranges["z"],
                        step=1.0,
                        hint="z swept at the current x, y and orientation",
                    ),
                }
                for field, handle in self.range_inputs.items():
                    handle.on_update(lambda _, field=field: self._on_range(field))
                self.roll_chart = add_actuator_chart(
                    gui, "Actuators against roll (figures 4.17, 4.18)", "roll (deg)"
                )
                self.z_chart = add_actuator_chart(gui, "Actuators against z", "z (mm)")
        self.frame = scene.add_frame("/workspace", show_axes=False)
        self.surface = None
        self.cloud = None
        ball = meshes.ball()
        self.ellipsoid_frame = scene.add_frame("/accuracy", show_axes=False)
        self.ellipsoid_mesh = scene.add_mesh_simple(
            "/accuracy/ellipsoid",
            ball.vertices,
            ball.faces,
            color=ELLIPSOID_COLOR,
            opacity=ELLIPSOID_OPACITY,
        )
        self.plots = Throttle(self.redraw_plots, REDRAW, session.lock, closed)
        self.yaw_requests = Throttle(self._request_yaw, YAW_INTERVAL, session.lock, closed)
        session.analysis_hooks.append(self.on_pose)
        self.on_pose()

    # --------------------------------------------------------------- pose hook
    def on_pose(self) -> None:
        """After every pose change (lock held): accuracy if live, yaw range if the position
        or construction moved, the plots, and the workspace's out-of-date note; with the
        option on, a recomputation if the construction changed."""
        s = self.session
        if self.live.value:
            self.update_accuracy()
        if (s.design, tuple(s.pose[:3])) != self._yaw_key:
            self.yaw_requests.request()
        self.plots.request()
        if s.design != self._last_design:
            self._last_design = s.design
            if self.auto.value:
                self._start(quiet_refusal=True)
        self._show_stale()

    def _show_stale(self) -> None:
        s, r = self.session, self.result
        if r is None:
            note = ""
        elif r.design != s.design:
            note = "*Out of date*: the construction changed since this workspace was computed."
        elif not np.array_equal(r.workspace.orientation, s.pose[3:]):
            note = "*Out of date*: the orientation changed since this workspace was computed."
        else:
            note = ""
        self.stale.content = note

    # --------------------------------------------------------------- workspace
    def compute(self) -> bool:
        """Start computing the workspace of the current construction and orientation.

        Returns False (and says so) while a computation is still running.
        """
        s = self.session
        if s.closed:
            return False
        with s.lock:
            return self._start(quiet_refusal=False)

    def _start(self, quiet_refusal: bool) -> bool:
        s = self.session
        if self.job.busy and not quiet_refusal:
            s.say("Workspace: a computation is already running")
            return False
        n = int(self.resolution.value)
        self.compute_button.disabled = True
        self.progress.value = 0.0
        self.progress.animated = True
        self.progress.visible = True
        s.say(f"Workspace: computing at {n}³ grid nodes, {_degrees_text(s.pose[3:])}")
        self.job.request(s.design, s.pose[3:].copy(), n)
        return True

    def _compute(self, design: Design, rpy: np.ndarray, n: int) -> WorkspaceResult:
        start = time.perf_counter()
        ws = constant_orientation_workspace(design, rpy, n, progress=self._on_progress)
        return WorkspaceResult(design, ws, time.perf_counter() - start)

    def _on_progress(self, done: int, total: int) -> None:
        with self.session.lock:
            self.progress.value = GRID_SHARE * done / total

    def _publish(self, args, result: WorkspaceResult) -> None:
        s = self.session
        self.result = result
        with s.client.atomic():
            self._draw(result)
            self.summary.content = describe_workspace(result)
            self._show_stale()
            self.progress.value = 100.0
            self.progress.animated = False
            if not self.job.waiting:
                self.compute_button.disabled = False
        ws = result.workspace
        s.say(
            f"Workspace: volume {ws.volume / MM3_PER_M3:.4g} m³ ± {ws.volume_error / MM3_PER_M3:.2g}"
            f" m³ ({len(ws.axes[0])}³ grid, {result.seconds:.2f} s)"
        )

    def _draw(self, result: WorkspaceResult) -> None:
        """Replace the drawn surface and points (none for an empty workspace)."""
        if not len(result.points):
            for node in (self.surface, self.cloud):
                if node is not None:
                    node.remove()
            self.surface = self.cloud = None
            return
        scene = self.session.client.scene
        self.surface = scene.add_mesh_simple(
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
        self.cloud = scene.add_point_cloud(
            "/workspace/points",
            result.points.astype(np.float32),
            colors,
            point_size=POINT_SIZE * float(np.min(result.workspace.cell)),
            point_shape="circle",
            precision="float32",
        )
        self._apply_visibility()

    def _job_failed(self, args, exc: Exception) -> None:
        self.progress.visible = False
        self.compute_button.disabled = False
        self.session.warn("Workspace not computed", str(exc))

    def _on_show(self) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            self._apply_visibility()

    def _apply_visibility(self) -> None:
        self.frame.visible = bool(self.show.value)
        mode = self.draw_as.value
        if self.surface is not None:
            self.surface.visible = mode != "Points"
            self.cloud.visible = mode != "Surface"

    def _on_auto(self) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            if self.auto.value and self.result is not None and self.result.design != s.design:
                self._start(quiet_refusal=True)

    # --------------------------------------------------------------- accuracy
    def _on_sigma(self) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            try:
                sigmas = (
                    _sigma("Motor sigma", self.motor_sigma.value, "deg"),
                    _sigma("Piston sigma", self.piston_sigma.value, "mm"),
                )
            except ValueError as exc:
                self.session.warn("Invalid sigma", f"{exc}; the previous values are kept")
                with s._quietly():
                    self.motor_sigma.value, self.piston_sigma.value = self.sigmas
                return
            self.sigmas = sigmas
            self.update_accuracy()

    def _on_live(self) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            if self.live.value:
                self.update_accuracy()

    def _on_show_ellipsoid(self) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            self.ellipsoid_frame.visible = bool(self.show_ellipsoid.value)

    def update_accuracy(self) -> None:
        """Error ellipsoid at the session's pose for the accepted sigmas: text and drawing."""
        s = self.session
        with s.lock:
            motor, piston = self.sigmas
            try:
                e = error_ellipsoid(s.design, s.pose, math.radians(motor), piston)
            except np.linalg.LinAlgError:
                e = None
            self.ellipsoid = e
            with s.client.atomic():
                if e is None or not np.all(np.isfinite(e.covariance)):
                    self.ellipsoid, self.factor = None, None
                    self.accuracy_text.content = (
                        "**Singular pose**: the platform error is unbounded here."
                    )
                    self.ellipsoid_mesh.visible = False
                    return
                largest = float(e.position_axes[0])
                target = ELLIPSOID_SIZE * s.design.inner_radius
                self.factor = exaggeration(largest, target) if largest > 0 else None
                self.accuracy_text.content = describe_accuracy(e, self.factor)
                self.ellipsoid_mesh.visible = self.factor is not None
                if self.factor is None:
                    return
                turn = e.position_directions.copy()
                if np.linalg.det(turn) < 0:
                    turn[:, 2] = -turn[:, 2]
                self.ellipsoid_frame.position = s.pose[:3]
                self.ellipsoid_frame.wxyz = SO3.from_matrix(turn).wxyz
                # A zero axis would flatten the sphere's normals: keep a sliver of it.
                axes = np.maximum(self.factor * e.position_axes, 1e-6 * target)
                self.ellipsoid_mesh.scale = tuple(float(a) for a in axes)

    # --------------------------------------------------------------- yaw range
    def _request_yaw(self) -> None:
        s = self.session
        key = (s.design, tuple(s.pose[:3]))
        if key != self._yaw_key:
            self._yaw_key = key
            self.yaw_job.request(s.design, s.pose[:3].copy())

    def _publish_yaw(self, args, yr: YawRange) -> None:
        _, position = args
        self.yaw = (position, yr)
        self.yaw_text.content = describe_yaw(position, yr)

    def _yaw_failed(self, args, exc: Exception) -> None:
        self.yaw = None
        self.yaw_text.content = f"**Yaw range** not computed: {exc}"

    # --------------------------------------------------------------- plots
    def _on_range(self, field: str) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        with s.lock:
            handle = self.range_inputs[field]
            try:
                self._ranges[field] = _range(*RANGE_NAMES[field], handle.value)
            except ValueError as exc:
                s.warn("Invalid range", f"{exc}; the previous range is kept")
                with s._quietly():
                    handle.value = self._ranges[field]
                return
            self.plots.request()

    def plot_poses(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The roll samples (deg), their poses (K, 6), the z samples (mm), their poses."""
        pose = self.session.pose
        rolls = np.linspace(*self._ranges["roll"], PLOT_SAMPLES)
        zs = np.linspace(*self._ranges["z"], PLOT_SAMPLES)
        roll_poses = np.tile(pose, (PLOT_SAMPLES, 1))
        roll_poses[:, 3] = np.radians(rolls)
        z_poses = np.tile(pose, (PLOT_SAMPLES, 1))
        z_poses[:, 2] = zs
        return rolls, roll_poses, zs, z_poses

    def redraw_plots(self) -> None:
        """Recompute both charts by the inverse kinematics (skipped when nothing changed)."""
        s = self.session
        key = (s.design, tuple(s.pose), self._ranges["roll"], self._ranges["z"])
        if key == self._plot_key:
            return
        self._plot_key = key
        rolls, roll_poses, zs, z_poses = self.plot_poses()
        with s.client.atomic():
            for chart, x, poses in (
                (self.roll_chart, rolls, roll_poses),
                (self.z_chart, zs, z_poses),
            ):
                values = display_actuators(inverse_kinematics(s.design, poses))
                chart.data = chart_data(x, values)


def build(session) -> None:
    """Add the Workspace tab to a session (``session.workspace_panel``)."""
    session.workspace_panel = WorkspacePanel(session)
