"""The Replay tab: open a recorded ``.ikd`` file and play it back.

The file is read by :func:`hybridpm.ikd.read_ikd` (a malformed file is refused with its
line and the reason; at most :data:`MAX_BYTES`).  If its construction differs from the
session's, the file's construction is applied and the user is told.  Playback runs at the
recorded speed in its own thread, moving the platform sample by sample (the scene, the
pose sliders, the readouts and the plots follow); a time slider seeks.  The demonstration
is stopped when playback starts, and playback pauses when the pose is changed by other
means.
"""

from __future__ import annotations

import threading
import time

import numpy as np
import viser

from hybridpm import inverse_kinematics
from hybridpm.io.ikd import IKDData, IKDError, read_ikd

from .history_plot import REDRAW, add_actuator_chart, chart_data, display_actuators
from .throttle import Throttle

#: Largest file accepted (bytes).
MAX_BYTES = 50 * 2**20
#: Playback frame rate (frames per second).
RATE = 30.0
#: Largest difference between a file's actuator columns and the inverse kinematics of its
#: poses (deg or mm) that goes without a remark.
ACTUATOR_TOL = 1e-6
_FIELDS = ("inner_radius", "outer_radius", "stroke")


class ReplayPanel:
    """Upload button, file summary, play and pause, time slider and the recorded actuators.

    Attributes
    ----------
    data : IKDData or None
        The file loaded.
    index : int
        The sample shown.
    """

    def __init__(self, session):
        self.session = session
        self.data: IKDData | None = None
        self.index = 0
        self.name = ""
        self._times = np.zeros(1)
        self._poses = np.zeros((1, 6))
        self._setting = False
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._origin = 0.0  # monotonic clock at file time 0 while playing
        gui = session.client.gui
        with session.tabs.add_tab("Replay", viser.Icon.MOVIE):
            self.upload = gui.add_upload_button(
                "Open .ikd",
                icon=viser.Icon.FILE_UPLOAD,
                hint="a recorded .ikd file (at most 50 MB)",
            )
            self.upload.on_upload(lambda _: self._on_upload())
            self.info = gui.add_markdown("No file opened.")
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.play_button.on_click(lambda _: self.play())
            self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
            self.pause_button.on_click(lambda _: self.pause("pause pressed"))
            self.time_slider = gui.add_slider(
                "Time (s)", min=0.0, max=1.0, step=0.01, initial_value=0.0, disabled=True
            )
            self.time_slider.on_update(lambda _: self._on_time())
            self.chart = add_actuator_chart(gui, "Recorded actuators, played so far", "time (s)")
        self.throttle = Throttle(self._redraw, REDRAW, session.lock, lambda: session.closed)

    @property
    def playing(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # --------------------------------------------------------------- opening
    def _on_upload(self) -> None:
        if self.session.closed:
            return
        uploaded = self.upload.value
        self.load(uploaded.name, uploaded.content)

    def load(self, name: str, content: bytes) -> bool:
        """Open the bytes of an ``.ikd`` file; False (and a message) if it is refused."""
        s = self.session
        if len(content) > MAX_BYTES:
            with s.lock:
                s.warn(
                    "File too large",
                    f"{name} has {len(content) / 2**20:.1f} MB, more than the "
                    f"{MAX_BYTES // 2**20} MB accepted; nothing was opened",
                )
            return False
        try:
            data = read_ikd(bytes(content))
        except IKDError as exc:
            with s.lock:
                s.warn(
                    "Invalid .ikd file",
                    f"{name}: line {exc.line}: {exc.reason}; nothing was opened",
                )
            return False
        if len(data.samples) == 0:
            with s.lock:
                s.warn("Empty .ikd file", f"{name} holds no samples; nothing was opened")
            return False
        with s.lock:
            self.pause("new file")
            notes = [self._apply_construction(data)]
            notes.append(self._check_actuators(data))
            self.data, self.name = data, name
            self._times = data.times - data.times[0]
            self._poses = data.poses
            duration = float(self._times[-1])
            with s._quietly():
                self.time_slider.max = max(duration, self.time_slider.step)
                self.time_slider.value = 0.0
            self.time_slider.disabled = False
            self.play_button.disabled = False
            self.chart.scales = {
                "x": {"time": False, "auto": False, "range": (0.0, max(duration, 1e-3))},
                "deg": {"auto": True},
                "mm": {"auto": True},
            }
            # The first sample is shown before the file is announced as open.
            self.show(0)
            summary = f"**{name}**: {len(self._times)} samples over {duration:.2f} s."
            self.info.content = "  \n".join([summary, *filter(None, notes)])
            s.say(f"Opened {name}: {len(self._times)} samples over {duration:.2f} s")
            for note in filter(None, notes):
                s.say(note)
        return True

    def _apply_construction(self, data: IKDData) -> str:
        """Take the file's construction if it differs from the session's; the note to show."""
        s = self.session
        wanted = (data.inner_radius, data.outer_radius, data.stroke)
        if tuple(getattr(s.design, f) for f in _FIELDS) == wanted:
            return ""
        design = s.design.with_changes(**dict(zip(_FIELDS, wanted, strict=True)))
        with s._quietly():
            for field, value in zip(_FIELDS, wanted, strict=True):
                s.construction[field].value = value
        s.set_design(design)
        return (
            "The file's construction was applied: inner radius {:g} mm, outer radius {:g} mm, "
            "max stroke {:g} mm.".format(*wanted)
        )

    def _check_actuators(self, data: IKDData) -> str:
        """A note if the file's actuator columns disagree with its poses' inverse kinematics."""
        ik = display_actuators(inverse_kinematics(self.session.design, data.poses))
        gap = float(np.max(np.abs(np.atleast_2d(ik) - data.samples[:, 7:13])))
        if gap <= ACTUATOR_TOL:
            return ""
        return (
            f"The file's actuator columns differ from the inverse kinematics of its poses "
            f"by up to {gap:.3g} (deg or mm); the poses are replayed."
        )

    # -------------------------------------------------------------- playback
    def show(self, index: int) -> None:
        """Put the platform at sample ``index`` of the file."""
        s = self.session
        with s.lock:
            self.index = int(index)
            self._setting = True
            try:
                s.set_pose(self._poses[self.index], sliders=True)
            finally:
                self._setting = False
            with s._quietly():
                self.time_slider.value = min(float(self._times[self.index]), self.time_slider.max)
            self.throttle.request()

    def seek(self, t: float) -> None:
        """Show the last sample at or before time ``t`` (s from the file's start)."""
        with self.session.lock:
            if self.data is None:
                return
            index = max(int(np.searchsorted(self._times, t, side="right")) - 1, 0)
            self._origin = time.monotonic() - float(self._times[index])
            self.show(index)

    def _on_time(self) -> None:
        s = self.session
        if s._quiet or s.closed:
            return
        self.seek(float(self.time_slider.value))

    def play(self) -> None:
        """Play from the sample shown (from the start if at the end), at recorded speed."""
        s = self.session
        with s.lock:
            if self.data is None or self.playing:
                return
            if s.demo_running:
                s.stop_demo("replay")
            if self.index >= len(self._times) - 1:
                self.show(0)
            self._origin = time.monotonic() - float(self._times[self.index])
            self._stop.clear()
            self._thread = threading.Thread(target=self._loop, name="hybridpm-replay", daemon=True)
            self.play_button.disabled = True
            self.pause_button.disabled = False
            s.say(f"Replay of {self.name} from {self._times[self.index]:.2f} s")
            self._thread.start()

    def pause(self, why: str = "") -> None:
        """Stop playing (from any thread); the platform stays at the sample shown."""
        self._stop.set()
        with self.session.lock:
            if self._thread is None:
                return
            self._thread = None
            self._stopped("Replay paused" + (f" ({why})" if why else ""))

    def _stopped(self, text: str) -> None:
        self.play_button.disabled = self.data is None
        self.pause_button.disabled = True
        self.throttle.flush()
        self.session.say(text)

    def _loop(self) -> None:
        last = len(self._times) - 1
        while not self._stop.wait(1.0 / RATE):
            with self.session.lock:
                if self._stop.is_set() or self.session.closed:
                    return
                t = time.monotonic() - self._origin
                index = min(int(np.searchsorted(self._times, t, side="right")) - 1, last)
                if index > self.index:
                    self.show(index)
                if self.index >= last:
                    self._thread = None
                    self._stopped(f"Replay of {self.name} finished")
                    return

    def on_pose_change(self) -> None:
        """Pause when the pose is changed by anything but the replay (a pose hook)."""
        if not self._setting and self._thread is not None:
            self.pause("the pose was changed")

    def _redraw(self) -> None:
        n = self.index + 1
        self.chart.data = chart_data(self._times[:n], self.data.samples[:n, 7:13])


def build(session) -> None:
    """Add the Replay tab to a session (``session.replay_panel``)."""
    panel = ReplayPanel(session)
    session.replay_panel = panel
    session.on_pose_change.append(panel.on_pose_change)
