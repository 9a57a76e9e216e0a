"""The Replay tab: open a recorded ``.ikd`` file and play it back.

The file is read by :func:`hybridpm.io.ikd.read_ikd` (a malformed file is refused with its
line and the reason; at most :data:`MAX_BYTES`).  The session state opens it (applying its
construction, leg geometry included, and its tool frame if they differ) and plays it at the
recorded speed; this view shows the file, the play and pause buttons, the time slider and
the recorded actuators played so far, also for a motion opened elsewhere (an imported
trajectory played from the Trajectory tab).
"""

from __future__ import annotations

import numpy as np
import viser

from hybridpm.io.ikd import IKDError, read_ikd

from ..jobs import Coalescer
from ..text import plain
from .base import View
from .charts import REDRAW, add_actuator_chart, chart_data

#: Largest file accepted (bytes).
MAX_BYTES = 50 * 2**20


class ReplayView(View):
    """``Open .ikd``, the file summary, ``Play``, ``Pause``, ``Time (s)`` and a chart."""

    title = "Replay"
    icon = viser.Icon.MOVIE

    def build(self) -> None:
        gui = self.gui
        self.upload = gui.add_upload_button(
            "Open .ikd", icon=viser.Icon.FILE_UPLOAD, hint="a recorded .ikd file (at most 50 MB)"
        )
        self.bind.on_upload(self.upload, self._on_upload)
        self.info = gui.add_markdown("No file opened.")
        self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, disabled=True)
        self.bind.on_click(self.play_button, self.state.play)
        self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
        self.bind.on_click(self.pause_button, lambda: self.state.pause("pause pressed"))
        self.time_slider = gui.add_slider(
            "Time (s)", min=0.0, max=1.0, step=0.01, initial_value=0.0, disabled=True
        )
        self.bind.on_change(
            self.time_slider, lambda: self.state.seek(float(self.time_slider.value))
        )
        self.chart = add_actuator_chart(gui, "Recorded actuators, played so far", "time (s)")
        self._redraw = Coalescer(self.ctx.scheduler, self.state.owner, self.redraw, REDRAW)
        self.on("replay", self._on_replay)

    def _on_upload(self) -> None:
        uploaded = self.upload.value
        self.load(uploaded.name, uploaded.content)

    def load(self, name: str, content: bytes) -> bool:
        """Open the bytes of an ``.ikd`` file; False (and a message) if it is refused."""
        state = self.state
        if len(content) > MAX_BYTES:
            state.warn(
                "File too large",
                f"{name} has {len(content) / 2**20:.1f} MB, more than the "
                f"{MAX_BYTES // 2**20} MB accepted; nothing was opened",
            )
            return False
        try:
            data = read_ikd(bytes(content))
        except IKDError as exc:
            state.warn(
                "Invalid .ikd file", f"{name}: line {exc.line}: {exc.reason}; nothing was opened"
            )
            return False
        if len(data.samples) == 0:
            state.warn("Empty .ikd file", f"{name} holds no samples; nothing was opened")
            return False
        state.open_replay(name, data)
        return True

    def _opened(self, notes: list[str]) -> None:
        motion = self.state.replay
        summary = (
            f"**{plain(motion.name)}**: {len(motion.times)} samples over {motion.duration:.2f} s."
        )
        self.info.content = "  \n".join([summary, *(plain(n) for n in notes)])
        self.chart.scales = {
            "x": {"time": False, "auto": False, "range": (0.0, max(motion.duration, 1e-3))},
            "deg": {"auto": True},
            "mm": {"auto": True},
        }
        with self.bind.quietly():
            self.time_slider.max = max(motion.duration, self.time_slider.step)

    def _on_replay(self, change) -> None:
        state, motion = self.state, self.state.replay
        if motion is None:
            return
        if change is not None and change.detail is not None:  # a file opened: its notes
            self._opened(change.detail)
        playing = state.replay_playing
        self.play_button.disabled = playing
        self.pause_button.disabled = not playing
        self.time_slider.disabled = False
        self.bind.follow(
            self.time_slider, min(float(motion.times[state.replay_index]), self.time_slider.max)
        )
        if playing:
            self._redraw.request()
        else:
            self._redraw.flush()
            self.redraw()

    def redraw(self) -> None:
        """Draw the recorded actuators up to the sample shown."""
        motion, n = self.state.replay, self.state.replay_index + 1
        if motion is not None:
            self.chart.data = chart_data(
                motion.times[:n], np.asarray(motion.data.samples[:n, 7:13])
            )
