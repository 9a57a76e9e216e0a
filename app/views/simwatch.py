"""The playback of the Watch tab (Simulate mode): the simulated platform beside the commanded one.

While a simulation is shown, the main scene's platform is the *simulated* one (the session
pose, moved by :class:`~app.state.simulation.SimulationPlayback`) and a translucent ghost
with its legs stands at the *commanded* pose of the same time.  Play, pause, the speed and
the time slider drive the playback; moving the pose any other way pauses it and hides the
ghost.
"""

from __future__ import annotations

import viser

from ..state.simulation import SPEEDS
from ..text import plain
from .base import View
from .ghosts import MovingGhost

#: Speed choices shown, in the order of :data:`~app.state.simulation.SPEEDS`.
SPEED_LABELS = tuple("1x (real time)" if s == 1 else f"{s:g}x" for s in SPEEDS)
NOTHING = "No simulation yet: set one up and press *Run* in the Run tab."


class SimulationWatchView(View):
    """``Play``, ``Pause``, ``Speed``, ``Time (s)``, ``Show commanded platform`` and the ghost.

    Attributes
    ----------
    ghost : MovingGhost
        The commanded platform.
    """

    title = "Watch"
    icon = viser.Icon.EYE

    def build(self) -> None:
        gui, playback = self.gui, self.state.simulation
        self.info = gui.add_markdown(NOTHING)
        self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY, disabled=True)
        self.bind.on_click(self.play_button, playback.play)
        self.pause_button = gui.add_button("Pause", icon=viser.Icon.PLAYER_PAUSE, disabled=True)
        self.bind.on_click(self.pause_button, lambda: playback.pause("pause pressed"))
        self.speed = gui.add_dropdown("Speed", SPEED_LABELS, initial_value=SPEED_LABELS[0])
        self.bind.on_change(
            self.speed, lambda: playback.set_speed(SPEEDS[SPEED_LABELS.index(self.speed.value)])
        )
        self.time_slider = gui.add_slider(
            "Time (s)", min=0.0, max=1.0, step=0.01, initial_value=0.0, disabled=True
        )
        self.bind.on_change(self.time_slider, lambda: playback.seek(float(self.time_slider.value)))
        self.show_ghost = gui.add_checkbox(
            "Show commanded platform", True, hint="a translucent platform at the commanded pose"
        )
        self.bind.on_change(self.show_ghost, self._draw_ghost)
        self.ghost = MovingGhost(self.scene)
        self.on("simulation", self._on_simulation)
        self.on("pose", self._on_pose)
        self.on("design", lambda _: self._on_simulation(None))

    def _on_simulation(self, change) -> None:
        playback = self.state.simulation
        if change is not None and change.detail == "opened":
            self._opened()
        playable, playing = playback.playable, playback.playing
        self.play_button.disabled = not playable or playing
        self.pause_button.disabled = not playing
        self.time_slider.disabled = not playable
        if playback.result is not None and playback.design != self.state.design:
            self.info.content = (
                f"**{plain(playback.label)}** was simulated with another construction: run it "
                "again in the Run tab to watch it."
            )
        elif playback.result is not None:
            self.info.content = self._summary()
        if playable:
            self.bind.follow(
                self.time_slider,
                min(max(playback.time, self.time_slider.min), self.time_slider.max),
            )
        self._draw_ghost()

    def _on_pose(self, change) -> None:
        if change.source != "simulation":  # its frame change draws the ghost
            self._draw_ghost()

    def _opened(self) -> None:
        playback, slider = self.state.simulation, self.time_slider
        if not playback.playable:
            return
        start, end = playback.start, playback.end
        with self.bind.quietly():
            # Widen before narrowing, so min never passes max on the way.
            slider.max = max(end, start + slider.step, slider.min)
            slider.min = start
            slider.max = max(end, start + slider.step)

    def _summary(self) -> str:
        playback = self.state.simulation
        return (
            f"**{plain(playback.label)}**: {playback.end - playback.start:.4g} s simulated. The "
            "solid platform is the simulated one, the translucent one the commanded pose."
        )

    def _draw_ghost(self) -> None:
        playback = self.state.simulation
        commanded = playback.commanded
        if self.show_ghost.value and commanded is not None and playback.playable:
            self.ghost.show(self.state.design, commanded)
        else:
            self.ghost.hide()
