"""The frames of an animation, shown on the session one at a time: :class:`Animation`.

An animation is of the demonstration, of the file opened for replay or of the simulation
result, at ``frames`` times ``1 / fps`` apart from the start of the motion.  Each frame puts
the whole session at that time, as its playback would (the replay and the simulation are
sought, so the sliders, the readouts and the simulation's ghost follow), and the view's
job renders it; the demonstration's frames are its smooth random motion drawn from
:data:`DEMO_SEED`, so one start pose gives the same animation every time.  When it is over
(done, cancelled or failed) :meth:`Animation.restore` puts back what the session showed.
Nothing here imports viser.
"""

from __future__ import annotations

import threading

import numpy as np

from .motions import DemoMotion, DemoStuck

SOURCES = ("Demonstration", "Replay", "Simulation")
#: Seed of the demonstration's random motion in an animation.
DEMO_SEED = 0


def sources(state) -> list[str]:
    """The sources the session can animate now: the demonstration, the replay when a file
    is open, the simulation when there is a result of the current construction."""
    out = [SOURCES[0]]
    if state.replay is not None:
        out.append(SOURCES[1])
    if state.simulation.playable:
        out.append(SOURCES[2])
    return out


class Animation:
    """``frames`` frames of ``source`` (one of :data:`SOURCES`) at ``fps`` of ``state``.

    Made holding the session lock (the click that asks for it): it stops every motion and
    remembers what the session shows.  ValueError when the source is not available or the
    frames last longer than its motion.  :meth:`prepare`, :meth:`show` and
    :meth:`restore` are called from the rendering job; the last two take the lock.

    Attributes
    ----------
    source : str
    times : array (frames,)
        Seconds from the start of the motion.
    ended : threading.Event
        Set once :meth:`restore` has run.
    """

    def __init__(self, state, source: str, frames: int, fps: float):
        if source not in sources(state):
            raise ValueError(f"{source.lower()}: nothing to animate (open or run one first)")
        self.state, self.source = state, source
        self.times = np.arange(int(frames)) / float(fps)
        self.design = state.design
        span, length = float(self.times[-1]), self._length()
        if length is not None and span > length + 1e-9:
            raise ValueError(
                f"frames: {frames} frames at {fps:g} fps last {span:.3g} s, the "
                f"{source.lower()} {length:.3g} s: at most {int(length * fps) + 1} frames at "
                "this rate"
            )
        state.stop_motion("animation")
        self._pose, self._actuators = state.pose, state.actuators
        self._replay, self._replay_index = state.replay, state.replay_index
        sim = state.simulation
        self._result = sim.result
        self._sim_time = sim.time if sim.shown else None
        self._poses: np.ndarray | None = None
        self.ended = threading.Event()

    def _length(self) -> float | None:
        """Seconds the source's motion lasts (None: the demonstration has no end)."""
        if self.source == "Replay":
            return self.state.replay.duration
        if self.source == "Simulation":
            return self.state.simulation.end - self.state.simulation.start
        return None

    def prepare(self) -> None:
        """Draw the demonstration's poses (without the lock: it only reads the design);
        ValueError when no demonstration can start from the pose."""
        if self.source != "Demonstration":
            return
        try:
            motion = DemoMotion(self.design, self._pose, np.random.default_rng(DEMO_SEED))
            self._poses = np.array([motion.pose_at(t) for t in self.times])
        except DemoStuck as exc:
            raise ValueError(f"no demonstration from this pose: {exc}") from None

    def show(self, k: int) -> None:
        """Put the session at frame ``k``; ValueError when the session changed underneath
        (another construction, file or simulation)."""
        state = self.state
        with state.changing():
            if state.design != self.design:
                raise ValueError("the construction changed during the animation")
            t = float(self.times[k])
            if self.source == "Replay":
                if state.replay is not self._replay:
                    raise ValueError("another file was opened during the animation")
                state.seek(t)
            elif self.source == "Simulation":
                sim = state.simulation
                if sim.result is not self._result or not sim.playable:
                    raise ValueError("the simulation changed during the animation")
                sim.seek(sim.start + t)
            else:
                state.set_pose(self._poses[k], source="demo")

    def restore(self) -> None:
        """Put back the pose, the replay's sample and the simulation time shown before
        (nothing once the session is closed or shows another construction)."""
        state = self.state
        try:
            with state.changing():
                if state.closed or state.design != self.design:
                    return
                if self._replay is not None and state.replay is self._replay:
                    state.seek(float(self._replay.times[self._replay_index]))
                sim = state.simulation
                if self._sim_time is not None and sim.result is self._result and sim.playable:
                    sim.seek(self._sim_time)
                else:
                    state.set_pose(self._pose, actuators=self._actuators, source="animation")
        finally:
            self.ended.set()
