"""A session's simulation result and its playback: :class:`SimulationPlayback`.

The Simulate tab runs a closed-loop simulation (:mod:`hybridpm.dynamics.simulate`) and opens
its result here.  Playing it back moves the session's pose along the *simulated* platform
(pose changes with source ``"simulation"``), in real time or slowed, while :attr:`commanded`
gives the commanded pose at the time shown (drawn as a ghost).  As with the replay, a pose
changed by anyone else pauses the playback; the demonstration and the replay pause it too.
A result is played only on the construction it was simulated with.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from hybridpm.model.design import Design

from ..jobs import Player

if TYPE_CHECKING:
    from hybridpm.dynamics.simresult import SimulationResult

    from .session import SessionState

#: Playback frame rate (frames per second).
PLAYBACK_RATE = 30.0
#: Playback speeds offered (fraction of real time).
SPEEDS = (1.0, 0.5, 0.25, 0.1)


class SimulationPlayback:
    """The last simulation result of a session, the time shown and its player.

    Changes are announced as ``"simulation"`` changes whose ``detail`` is ``"opened"`` (a
    new result), ``"frame"`` (a time shown) or ``"playback"`` (played, paused, speed).

    Parameters
    ----------
    state : SessionState
        The session: its lock, scheduler, design, pose and log.
    emit : callable(detail)
        Announces a ``"simulation"`` change.

    Attributes
    ----------
    result : SimulationResult or None
    design : Design or None
        The construction the result was simulated with.
    label : str
        What was simulated (the motion and the controller), as the user named it.
    time : float
        The simulation time shown (s).
    speed : float
        Playback speed (fraction of real time).
    shown : bool
        True while the session's pose is the simulated pose at :attr:`time`.
    """

    def __init__(self, state: SessionState, emit: Callable[[str], None]):
        self._state, self._emit = state, emit
        self.result: SimulationResult | None = None
        self.design: Design | None = None
        self.label = ""
        self.time = 0.0
        self.speed = 1.0
        self.shown = False
        self.player = Player(
            state.scheduler, state.owner, self._frame, PLAYBACK_RATE, on_end=self._ended
        )

    # ------------------------------------------------------------ reading
    @property
    def playing(self) -> bool:
        return self.player.running

    @property
    def playable(self) -> bool:
        """True when there is a result of the current construction to play."""
        return (
            self.result is not None and len(self.result) > 0 and self.design == self._state.design
        )

    @property
    def start(self) -> float:
        return float(self.result.times[0])

    @property
    def end(self) -> float:
        return float(self.result.times[-1])

    @property
    def commanded(self) -> np.ndarray | None:
        """The commanded pose (6,) at the time shown, None when no simulated pose is shown."""
        if not self.shown:
            return None
        return self.result.pose_at(self.time)[1]

    # ------------------------------------------------------------ changing
    def open(self, result: SimulationResult, design: Design, label: str) -> None:
        """Take a new result (of ``design``) and show its first sample."""
        state = self._state
        with state.changing():
            self.pause("new simulation")
            self.result, self.design, self.label = result, design, str(label)
            self.shown = False
            self.time = float(result.times[0]) if len(result) else 0.0
            self._emit("opened")
            if self.playable:
                self._show(self.time)

    def play(self) -> None:
        """Play from the time shown (from the start when at the end)."""
        state = self._state
        with state.changing():
            if not self.playable or self.playing:
                return
            state.stop_demo("simulation playback")
            state.pause("simulation playback")
            if self.time >= self.end:
                self.time = self.start
            self._show(self.time)
            state.say(
                f"Simulation playback from {self.time - self.start:.2f} s at {self.speed:g}x"
                " real time"
            )
            self._restart()
            self._emit("playback")

    def pause(self, why: str = "") -> None:
        """Stop playing; the platform stays at the time shown."""
        state = self._state
        with state.changing():
            if not self.playing:
                return
            self.player.stop()
            state.say("Simulation playback paused" + (f" ({why})" if why else ""))
            self._emit("playback")

    def seek(self, t: float) -> None:
        """Show the simulation at time ``t`` (s, clipped to the result); keeps playing if it
        was."""
        with self._state.changing():
            if not self.playable or not math.isfinite(t):
                return
            self._show(min(max(float(t), self.start), self.end))
            if self.playing:
                self._restart()

    def set_speed(self, speed: float) -> None:
        """Play at ``speed`` times real time (one of :data:`SPEEDS`); ValueError otherwise."""
        if speed not in SPEEDS:
            raise ValueError(
                f"speed must be one of {', '.join(f'{s:g}' for s in SPEEDS)}, got {speed!r}"
            )
        with self._state.changing():
            self.speed = float(speed)
            if self.playing:
                self._restart()
            self._emit("playback")

    def pose_changed(self, source: str) -> None:
        """Called on every pose change: one not made by the playback pauses it and leaves no
        simulated pose shown."""
        if source == "simulation":
            return
        self.shown = False
        if self.playing:
            self.pause("the pose was changed")

    # ------------------------------------------------------------ playing
    def _restart(self) -> None:
        # Player time runs at real speed: the simulation time is start + speed * it.
        self.player.start(offset=(self.time - self.start) / self.speed)

    def _show(self, t: float) -> None:
        simulated, _ = self.result.pose_at(t)
        self.time, self.shown = t, True
        try:
            self._state.set_pose(simulated, source="simulation")
        except ValueError as exc:  # a non-finite pose: a diverged run's last samples
            self.shown = False
            self.player.stop()
            self._state.warn("Simulation playback stopped", str(exc))
        self._emit("frame")

    def _frame(self, t: float) -> bool:
        with self._state.changing():  # the platform, the ghost and the slider move together
            self._show(min(self.start + self.speed * t, self.end))
            return self.shown and self.time < self.end

    def _ended(self) -> None:
        with self._state.changing():
            self._state.say("Simulation playback finished")
            self._emit("playback")
