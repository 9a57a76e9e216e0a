"""One browser tab: its pose, construction, recording, demonstration, GUI and scene.

viser runs GUI callbacks on a thread pool, so every handler takes the session lock and
reads the current handle values.  Setting a handle's value from Python runs its callbacks
at once in the same thread; ``_quiet`` marks those echoes so they are ignored.  It is True
only in the thread that is making the quiet change: a user's change arriving meanwhile from
another thread is not an echo, and waits for the session lock instead of being dropped.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections import deque

import numpy as np
import viser

from hybridpm import Design, inverse_kinematics, reachability
from hybridpm.io.ikd import format_ikd
from hybridpm.io.recording import MAX_SAMPLES, Recording
from hybridpm.kinematics.motion import random_segment
from hybridpm.model.legs import ACTUATOR_NAMES

from . import help_text, panels
from .scene import MechanismView
from .throttle import Throttle

DEFAULT_DESIGN = Design(1000.0, 1500.0, 2000.0)
POSE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw")
DEMO_RATE = 30.0
# Generous: the server sees the two clicks only after the browser (busy drawing with
# software WebGL) has passed them on, on a loaded machine over a second apart.
DOUBLE_CLICK_SECONDS = 1.5
LOG_LINES_SHOWN = 12
ANALYSIS_INTERVAL = 0.1


class Session:
    """The state and the GUI of one client.

    Parameters
    ----------
    client : viser.ClientHandle
    design : Design
        The construction to start with.
    seed : int, optional
        Seed of the demonstration's random motions.
    """

    def __init__(
        self, client: viser.ClientHandle, design: Design = DEFAULT_DESIGN, seed: int | None = None
    ):
        self.client = client
        self.lock = threading.RLock()
        self.design = design
        self.pose = design.reset_pose
        self.actuators = inverse_kinematics(design, self.pose)
        self.reach = reachability(design, self.pose)
        self.recording = Recording()
        self.sampling = False
        self._t0: float | None = None
        self.log: deque[str] = deque(maxlen=2000)
        self._quiet_owner: int | None = None
        self._rng = np.random.default_rng(seed)
        self._demo: threading.Thread | None = None
        self._demo_stop = threading.Event()
        self._last_click = -math.inf
        self.closed = False
        #: Hooks run after every pose change with the session lock held (extra panels).
        self.on_pose_change: list = []
        #: Heavier hooks (derived analyses) run at most ANALYSIS_INTERVAL apart, always
        #: ending on the latest pose: a fast slider or the demonstration does not pay
        #: them on every frame.  :meth:`settle` runs a pending one at once.
        self.analysis_hooks: list = []
        self._analysis = Throttle(self._analyse, ANALYSIS_INTERVAL, self.lock, lambda: self.closed)
        with client.atomic():
            self.view = MechanismView(client.scene, design)
            self._build_gui()
            self._frame_camera()
            self._show_pose()
        self.say("Ready: platform at the reset position")

    # ----------------------------------------------------------------- GUI
    def _build_gui(self) -> None:
        gui = self.client.gui
        gui.configure_theme(control_width="large", dark_mode=False)
        with gui.add_folder("Input parameters"):
            # Read-only text keeps the two decimals that a number box would drop.
            self.readouts = [
                gui.add_text(name, "", disabled=True, hint="degrees" if i < 3 else "mm")
                for i, name in enumerate(ACTUATOR_NAMES)
            ]
            self.status = gui.add_markdown("")
        self.tabs = gui.add_tab_group()
        with self.tabs.add_tab("Pose", viser.Icon.ARROWS_MOVE):
            self.pose_sliders = self._pose_sliders(gui)
        with self.tabs.add_tab("Construction", viser.Icon.TOOLS):
            d = self.design
            fields = [
                ("inner_radius", "Inner radius", "r_a of the motor legs (mm)"),
                (
                    "outer_radius",
                    "Outer radius",
                    "r_b of the piston legs (mm); must exceed the inner radius",
                ),
                ("stroke", "Max stroke", "maximum piston stroke (mm); the reset height"),
            ]
            self.construction = {
                field: gui.add_number(label, getattr(d, field), min=1.0, step=1.0, hint=hint)
                for field, label, hint in fields
            }
            for field, handle in self.construction.items():
                handle.on_update(lambda event, field=field: self._on_construction(field))
            self.construction_message = gui.add_markdown("")
        with self.tabs.add_tab("Analysis", viser.Icon.CHART_LINE):
            self.demo_toggle = gui.add_checkbox(
                "Demonstration",
                False,
                hint="smooth random motions; double-click the 3D view to stop",
            )
            self.demo_toggle.on_update(lambda _: self._on_demo_toggle())
            self.reset_button = gui.add_button("Reset position", icon=viser.Icon.HOME)
            self.reset_button.on_click(lambda _: self.reset_position())
        with self.tabs.add_tab("File", viser.Icon.FILE):
            self.sample_toggle = gui.add_checkbox(
                "Sample data", False, hint="record every change of the platform pose"
            )
            self.sample_toggle.on_update(lambda _: self._on_sample_toggle())
            self.sample_count = gui.add_number("Samples", 0, step=1, disabled=True)
            self.clear_button = gui.add_button("Clear data", icon=viser.Icon.TRASH)
            self.clear_button.on_click(lambda _: self.clear_data())
            self.file_name = gui.add_text("File name", "untitled.ikd")
            self.file_name.on_update(lambda _: self._on_file_name())
            self._file_name = self.file_name.value
            self.save_button = gui.add_button("Save", icon=viser.Icon.DOWNLOAD)
            self.save_button.on_click(lambda _: self.save())
        for build in panels.EXTRA_PANELS:
            build(self)
        with self.tabs.add_tab("Help", viser.Icon.HELP):
            gui.add_markdown(help_text.GUIDE)
        with gui.add_folder("Command line"):
            self.log_view = gui.add_markdown("")

    def _pose_sliders(self, gui) -> list:
        s = self.design.stroke
        ranges = [(-s, s), (-s, s), (0.0, 2 * s), (-180.0, 180.0), (-180.0, 180.0), (-180.0, 180.0)]
        hints = ["mm", "mm", "mm", "deg, about x", "deg, about y", "deg, about z"]
        sliders = []
        for label, (lo, hi), hint, value in zip(
            POSE_LABELS, ranges, hints, self._pose_display(self.pose), strict=True
        ):
            slider = gui.add_slider(label, min=lo, max=hi, step=0.1, initial_value=value, hint=hint)
            slider.on_update(lambda _: self._on_pose_input())
            sliders.append(slider)
        return sliders

    def _frame_camera(self) -> None:
        d = self.design
        camera = self.client.camera
        # The scene is in mm: widen viser's default clipping range (0.01 to 1000).
        camera.near = 0.01 * d.inner_radius
        camera.far = 50.0 * (d.outer_radius + 2 * d.stroke)
        camera.up_direction = (0.0, 0.0, 1.0)
        camera.position = (
            1.7 * d.outer_radius,
            -2.1 * d.outer_radius,
            0.55 * d.outer_radius + 1.05 * d.stroke,
        )
        camera.look_at = (0.0, 0.0, 0.5 * d.stroke)

    @staticmethod
    def _pose_display(pose: np.ndarray) -> list[float]:
        return [float(v) for v in pose[:3]] + [float(v) for v in np.degrees(pose[3:])]

    @property
    def _quiet(self) -> bool:
        return self._quiet_owner == threading.get_ident()

    @contextlib.contextmanager
    def _quietly(self):
        with self.lock:
            previous, self._quiet_owner = self._quiet_owner, threading.get_ident()
            try:
                yield
            finally:
                self._quiet_owner = previous

    # -------------------------------------------------------------- messages
    def say(self, text: str) -> None:
        """Add a line to the command-line panel (newest last)."""
        self.log.append(f"{time.strftime('%H:%M:%S')}  {text}")
        lines = list(self.log)[-LOG_LINES_SHOWN:]
        self.log_view.content = "```\n" + "\n".join(lines) + "\n```"

    def warn(self, title: str, text: str) -> None:
        """Tell the user about rejected input: a notification and a log line."""
        self.say(f"{title}: {text}")
        self.client.add_notification(title, text, color="red", auto_close_seconds=8.0)

    # ------------------------------------------------------------------ pose
    def _on_pose_input(self) -> None:
        if self._quiet or self.closed:
            return
        with self.lock:
            values = [float(s.value) for s in self.pose_sliders]
            pose = np.array(values[:3] + [math.radians(v) for v in values[3:]])
            if not np.all(np.isfinite(pose)):
                self.warn(
                    "Invalid pose", "pose values must be finite numbers; the last pose is kept"
                )
                self._show_pose()
                return
            if self.demo_running:
                self.stop_demo("pose changed by hand")
            self.set_pose(pose)

    def set_pose(self, pose: np.ndarray, *, sliders: bool = False) -> None:
        """Move the platform to ``pose`` (radians): IK, readouts, scene and recording.

        ``sliders`` also moves the pose sliders (for changes that did not come from them).
        """
        # One atomic block for the scene, the readouts and every panel's hook: the browser
        # applies them together and the event loop is woken once, not once per message.
        with self.lock, self.client.atomic():
            self.pose = np.array(pose, dtype=float)
            self.actuators = inverse_kinematics(self.design, self.pose)
            self.reach = reachability(self.design, self.pose)
            self._show_pose(sliders=sliders)
            if self.sampling:
                self._record()
            for hook in self.on_pose_change:
                hook()
            if self.analysis_hooks:
                self._analysis.request()

    def _analyse(self) -> None:
        with self.client.atomic():
            for hook in self.analysis_hooks:
                hook()

    def settle(self) -> None:
        """Bring the analysis hooks up to date with the current pose now."""
        self._analysis.flush()

    def _show_pose(self, sliders: bool = True) -> None:
        act = self.actuators
        shown = list(np.degrees(act[:3])) + list(act[3:])
        with self.client.atomic(), self._quietly():
            if sliders:
                for slider, value in zip(
                    self.pose_sliders, self._pose_display(self.pose), strict=True
                ):
                    slider.value = min(max(value, slider.min), slider.max)
            for handle, value, unit in zip(
                self.readouts, shown, ["deg"] * 3 + ["mm"] * 3, strict=True
            ):
                handle.value = f"{value:.2f} {unit}"
            reasons = self.reach.reasons(0)
            self.status.content = (
                "**Reachable**: every actuator and joint within its limits"
                if not reasons
                else "**Out of limits**: " + "; ".join(reasons)
            )
            self.view.update(self.pose, self.reach.legs(0))

    def reset_position(self) -> None:
        """Put the platform at (0, 0, stroke, 0, 0, 0)."""
        with self.lock:
            if self.demo_running:
                self.stop_demo("reset")
            self.say("Resetting platform position")
            self.set_pose(self.design.reset_pose, sliders=True)

    # ---------------------------------------------------------- construction
    def _on_construction(self, field: str) -> None:
        if self._quiet or self.closed:
            return
        with self.lock:
            handle = self.construction[field]
            value = float(handle.value)
            try:
                design = self.design.with_changes(**{field: value})
            except ValueError as exc:
                self.construction_message.content = f"**Rejected**: {exc}"
                self.warn("Invalid construction", f"{exc}; the previous value is kept")
                with self._quietly():
                    handle.value = getattr(self.design, field)
                return
            self.construction_message.content = ""
            self.set_design(design)
            self.say(f"{handle.label} changed to: {value:g} mm")

    def set_design(self, design: Design) -> None:
        """Change the construction: slider ranges, scene parts, and the pose recomputed."""
        with self.lock:
            stroke_changed = design.stroke != self.design.stroke
            self.design = design
            with self.client.atomic(), self._quietly():
                if stroke_changed:
                    s = design.stroke
                    for slider, (lo, hi) in zip(
                        self.pose_sliders[:3], [(-s, s), (-s, s), (0.0, 2 * s)], strict=True
                    ):
                        slider.min, slider.max = lo, hi
                self.view.set_design(design)
            pose = self.pose.copy()
            pose[:2] = np.clip(pose[:2], -design.stroke, design.stroke)
            pose[2] = np.clip(pose[2], 0.0, 2 * design.stroke)
            self.set_pose(pose, sliders=True)

    # --------------------------------------------------------- demonstration
    @property
    def demo_running(self) -> bool:
        return self._demo is not None and self._demo.is_alive()

    def _on_demo_toggle(self) -> None:
        if self._quiet or self.closed:
            return
        if self.demo_toggle.value:
            self.start_demo()
        else:
            self.stop_demo("toggle")

    def start_demo(self) -> None:
        """Start smooth random motions through reachable poses."""
        with self.lock:
            if self.demo_running:
                return
            if not self.reach.ok[0]:
                self.say(
                    "Demonstration starts from the reset position (current pose is out of limits)"
                )
                self.set_pose(self.design.reset_pose, sliders=True)
            self._demo_stop.clear()
            self._demo = threading.Thread(target=self._demo_loop, name="hybridpm-demo", daemon=True)
            self.client.scene.on_click()(self._on_scene_click)
            with self._quietly():
                self.demo_toggle.value = True
            self.say("Start demonstration")
            self._demo.start()

    def stop_demo(self, why: str = "") -> None:
        """Stop the demonstration (from any thread)."""
        self._demo_stop.set()
        with self.lock:
            if self._demo is None:
                return
            self._demo = None
            with contextlib.suppress(Exception):
                self.client.scene.remove_click_callback(self._on_scene_click)
            with self._quietly():
                self.demo_toggle.value = False
            self.say("Stop demonstration" + (f" ({why})" if why else ""))

    def _on_scene_click(self, event) -> None:
        now = time.monotonic()
        if now - self._last_click <= DOUBLE_CLICK_SECONDS:
            self._last_click = -math.inf
            self.stop_demo("double-click")
        else:
            self._last_click = now

    def _demo_loop(self) -> None:
        period = 1.0 / DEMO_RATE
        next_time = time.monotonic()
        while not self._demo_stop.is_set():
            with self.lock:
                path = random_segment(self.design, self.pose, self._rng, rate=DEMO_RATE)
            for pose in path[1:]:
                if self._demo_stop.is_set():
                    return
                with self.lock:
                    if self._demo_stop.is_set() or self.closed:
                        return
                    self.set_pose(pose, sliders=True)
                next_time += period
                delay = next_time - time.monotonic()
                if delay > 0:
                    self._demo_stop.wait(delay)
                elif delay < -5 * period:
                    # Far behind (a stall): restart the clock rather than rush frames out.
                    next_time = time.monotonic()
            if len(path) == 1:
                self._demo_stop.wait(0.2)

    # -------------------------------------------------------------- recording
    def _on_sample_toggle(self) -> None:
        if self._quiet or self.closed:
            return
        with self.lock:
            on = bool(self.sample_toggle.value)
            if on and self.recording.full:
                self.warn(
                    "Recording full", f"{MAX_SAMPLES:,} samples held; save and clear the data first"
                )
                with self._quietly():
                    self.sample_toggle.value = False
                return
            self.sampling = on
            if on:
                self._t0 = None
                self.say("Start sampling data")
            else:
                self.say(f"Stop sampling data ({len(self.recording)} samples held)")

    def _record(self) -> None:
        now = time.monotonic()
        if self._t0 is None:
            # Times continue from the last sample held, so a file's times never go back.
            held = self.recording.rows()
            self._t0 = now - (held[-1, 0] + 1.0 / DEMO_RATE if len(held) else 0.0)
        if not self.recording.add(now - self._t0, self.pose, self.actuators):
            self.sampling = False
            with self._quietly():
                self.sample_toggle.value = False
            self.warn(
                "Recording full",
                f"{MAX_SAMPLES:,} samples held: sampling stopped, nothing was dropped",
            )
            return
        self.sample_count.value = len(self.recording)

    def clear_data(self) -> None:
        with self.lock:
            n = len(self.recording)
            self.recording.clear()
            self._t0 = None
            self.sample_count.value = 0
            self.say(f"Data cleared ({n} samples removed)")

    def _on_file_name(self) -> None:
        if self._quiet or self.closed:
            return
        with self.lock:
            name = self.file_name.value.strip()
            if not name or any(c in name for c in '/\\:*?"<>|') or name in (".", ".."):
                self.warn(
                    "Invalid file name", f"{name!r} cannot name a file; keeping {self._file_name!r}"
                )
                with self._quietly():
                    self.file_name.value = self._file_name
                return
            if not name.lower().endswith(".ikd"):
                name += ".ikd"
                with self._quietly():
                    self.file_name.value = name
            self._file_name = name
            self.say(f"Data filename changed to: {name}")

    def ikd_bytes(self) -> bytes:
        """The recorded samples as the bytes of an ``.ikd`` file."""
        with self.lock:
            return format_ikd(self.design, self.recording.rows()).encode("utf-8")

    def save(self) -> None:
        """Download the recording as an ``.ikd`` file in the browser."""
        with self.lock:
            data, n, name = self.ikd_bytes(), len(self.recording), self._file_name
        self.client.send_file_download(name, data, save_immediately=True)
        self.say(f"Data saved to: {name} ({n} samples)")

    # --------------------------------------------------------------- closing
    def close(self) -> None:
        """Free the session: stop the demonstration thread."""
        self.closed = True
        self._demo_stop.set()
        thread = self._demo
        if thread is not None and thread is not threading.current_thread():
            thread.join(timeout=2.0)
