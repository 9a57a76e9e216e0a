"""The state of one browser tab, without any GUI: :class:`SessionState`.

It owns the design, the current :class:`~app.state.pose.PoseState`, the recording, the log,
the players of the demonstration, of a file's replay and of a design task's replay, and the
simulation playback (:class:`~app.state.simulation.SimulationPlayback`), and tells its
subscribers what changed.  Views subscribe to the kinds of :class:`Change` they show and
write their own handles; they change the state only through its methods.  Subscribers run
in the thread that made the
change, holding the session lock, inside one ``batch()`` (the app's atomic GUI update).

Kinds of change: ``"design"`` (before the pose it moves), ``"pose"`` (every new pose;
``source`` says who moved it), ``"readout"`` (the pose for the GUI's sliders and readouts:
with every change, but during a motion at most every :data:`READOUT_INTERVAL`, always
ending on the latest), ``"settled"`` (the pose for the heavier analyses, at most
every :data:`SETTLE_INTERVAL`, always ending on the latest), ``"load"`` (the mass
properties), ``"stiffness"`` (the actuator stiffnesses), ``"workspace"`` (a computed
workspace to share), ``"log"``, ``"notice"`` (a message for a notification), ``"recording"``,
``"file"``, ``"demo"``, ``"replay"``, ``"task"``, ``"tool"`` (the tool frame of the pose
sliders, see :meth:`SessionState.set_tool`) and ``"simulation"`` (see
:class:`~app.state.simulation.SimulationPlayback`).

**Tool frame.** With a tool set (:attr:`SessionState.tool`, a
:class:`~hybridpm.model.toolframe.ToolFrame`) the pose sliders show and set *commands* in
it (:attr:`SessionState.command`, :meth:`SessionState.set_command`); everything else (the
pose state, the recording, the analyses) stays in platform poses.  A saved recording holds
the commands in the tool frame of the moment it is saved, with its ``# tool:`` line, so
replaying it gives the same platform poses.  Without a tool (the default) commands are
platform poses and nothing differs from a session that never had one.

Over 400 lines: it is the one class every change of a session goes through (one lock, one
notification path), and each player's part is short.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hybridpm.analysis.elastic import PlatformLoad
from hybridpm.analysis.stiffness_views import StiffnessReadout
from hybridpm.analysis.workspace import PositionWorkspace
from hybridpm.io.ikd import IKDData, format_ikd
from hybridpm.io.recording import MAX_SAMPLES, Recording
from hybridpm.kinematics.inverse import inverse_kinematics
from hybridpm.model.design import Design
from hybridpm.model.toolframe import ToolFrame, commands_from_platform, platform_from_commands
from hybridpm.model.units import actuators_to_display, pose_to_display

from ..jobs import Coalescer, Owner, Player, Scheduler
from .load import LABELS as LOAD_LABELS
from .load import MassInputs
from .motions import DEMO_RATE, DemoMotion, DemoStuck, ReplayMotion, TaskMotion
from .pose import PoseState, pose_ranges
from .shortcuts import Shortcuts
from .simulation import SimulationPlayback
from .stiffness import LABELS as STIFFNESS_LABELS
from .stiffness import StiffnessInputs, readout_of

#: Seconds between two "settled" changes (the heavier analyses) while the user moves the
#: pose, and while a motion plays it (the demonstration, a replay): a shared server spends
#: its time on the motions' frames and the users' changes first.
SETTLE_INTERVAL = 0.1
MOTION_SETTLE_INTERVAL = 0.25
#: Seconds between two "readout" changes while a motion plays the pose: the 3D view moves
#: with every frame, while each slider or readout a browser redraws costs it milliseconds
#: (a demonstration's six pose sliders at 30 frames a second kept a core of a browser busy).
READOUT_INTERVAL = 0.1
#: The pose sources that are motions played by the server.
MOTIONS = frozenset({"demo", "replay", "task", "simulation"})
#: Lines kept in the log.
LOG_LINES = 2000
#: Replay frame rate (frames per second).
REPLAY_RATE = 30.0
#: Largest difference between a file's actuator columns and the inverse kinematics of its
#: poses (deg or mm) that goes without a remark.
ACTUATOR_TOL = 1e-6
#: Characters that cannot be in a file name.
_BAD_NAME_CHARS = '/\\:*?"<>|'
#: Why a pose change from each source stops the demonstration.
_STOPS_DEMO = {
    "user": "pose changed by hand",
    "actuators": "actuators moved by hand",
    "reset": "reset",
    "sweep": "sweep sample shown",
    "replay": "replay",
    "task": "task replay",
    "simulation": "simulation playback",
}
_CONSTRUCTION = {
    "inner_radius": "Inner radius",
    "outer_radius": "Outer radius",
    "stroke": "Max stroke",
}


@dataclass(frozen=True)
class Change:
    """What changed: ``kind`` (see the module docstring), the ``source`` of a pose change and
    kind-specific ``detail`` (a log line, a notice (title, text, color), ...)."""

    kind: str
    source: str = ""
    detail: object = None


class SessionState:
    """The state of one session.

    Parameters
    ----------
    design : Design
        The construction to start with; the platform starts at its reset pose.
    scheduler : Scheduler
        Runs the settled updates and the players' frames.
    seed : int, optional
        Seed of the demonstration's random motions.
    batch : callable, optional
        Returns the context every notification runs in (the app's atomic GUI update).
    clock : callable
        Seconds for the recording's times (``time.monotonic``).
    """

    def __init__(
        self,
        design: Design,
        scheduler: Scheduler,
        *,
        seed: int | None = None,
        batch: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.lock = threading.RLock()
        self.closed = False
        self.owner = Owner(self.lock, lambda: self.closed, batch)
        self.scheduler = scheduler
        self._clock = clock
        self._subscribers: dict[str, list[Callable[[Change], None]]] = {}
        self.pose_state = PoseState.of(design, design.reset_pose)
        self.tool: ToolFrame | None = None
        self.recording = Recording()
        self.sampling = False
        self._t0: float | None = None
        self.file_name = "untitled.ikd"
        self.load = MassInputs()
        self._massprops = (self.design, self.load, self.load.build(self.design))
        self.stiffness = StiffnessInputs()
        self._platform_load: tuple | None = None
        self._readout: tuple | None = None
        self.workspace: PositionWorkspace | None = None
        self.workspace_design: Design | None = None
        self.log: deque[str] = deque(maxlen=LOG_LINES)
        self._rng = np.random.default_rng(seed)
        self._settled = Coalescer(scheduler, self.owner, self._emit_settled, SETTLE_INTERVAL)
        self._readouts = Coalescer(
            scheduler, self.owner, lambda: self._emit("readout", "motion"), READOUT_INTERVAL
        )
        self._demo: DemoMotion | None = None
        self.demo_player = Player(scheduler, self.owner, self._demo_frame, DEMO_RATE)
        self.replay: ReplayMotion | None = None
        self.replay_index = 0
        self.replay_player = Player(
            scheduler, self.owner, self._replay_frame, REPLAY_RATE, on_end=self._replay_ended
        )
        self.task_motion: TaskMotion | None = None
        self.task_index = 0
        self.task_player = Player(
            scheduler, self.owner, self._task_frame, REPLAY_RATE, on_end=self._task_ended
        )
        self.simulation = SimulationPlayback(
            self, lambda detail: self._emit("simulation", detail=detail)
        )
        self.keys = Shortcuts(self)

    # ------------------------------------------------------------ reading
    @property
    def design(self) -> Design:
        return self.pose_state.design

    @property
    def pose(self) -> np.ndarray:
        return self.pose_state.pose

    @property
    def actuators(self) -> np.ndarray:
        return self.pose_state.actuators

    @property
    def command(self) -> np.ndarray:
        """The pose in the tool frame (6,): what the pose sliders show; the platform pose
        when no tool is set."""
        if self.tool is None:
            return self.pose
        return commands_from_platform(self.tool, self.pose)

    # ------------------------------------------------------------ notifying
    def subscribe(self, kind: str, fn: Callable[[Change], None]) -> Callable[[], None]:
        """Call ``fn(change)`` on every change of ``kind``; returns the unsubscribe call."""
        self._subscribers.setdefault(kind, []).append(fn)
        return lambda: self._subscribers[kind].remove(fn)

    @contextlib.contextmanager
    def changing(self):
        """Hold the lock and group every notification made inside into one batch."""
        with self.lock, self.owner.batch():
            yield

    def _emit(self, kind: str, source: str = "", detail: object = None) -> None:
        change = Change(kind, source, detail)
        for fn in list(self._subscribers.get(kind, ())):
            fn(change)

    def _emit_settled(self) -> None:
        with self.changing():
            self._emit("settled")

    def settle(self) -> None:
        """Bring the "readout" and "settled" subscribers up to date now (in this thread)."""
        self._readouts.flush()
        self._settled.flush()

    # ------------------------------------------------------------ messages
    def say(self, text: str) -> None:
        """Add a line to the log (newest last)."""
        with self.changing():
            line = f"{time.strftime('%H:%M:%S')}  {text}"
            self.log.append(line)
            self._emit("log", detail=line)

    def notify(self, title: str, text: str, color: str = "blue") -> None:
        """A message the views show as a notification."""
        with self.changing():
            self._emit("notice", detail=(title, text, color))

    def warn(self, title: str, text: str) -> None:
        """Tell the user about refused input or a problem: a log line and a red notice."""
        with self.changing():
            self.say(f"{title}: {text}")
            self.notify(title, text, "red")

    # ------------------------------------------------------------ pose
    def set_pose(self, pose, *, actuators=None, known=None, source: str = "user") -> None:
        """Move the platform to ``pose`` (design unit and radians).

        ``actuators`` are the actuator values of the pose when the caller knows them, and
        ``known`` what an actuator step knows of it (its ``KnownPose``); ``source`` names
        the mover ("user", "demo", "replay", "simulation", "actuators", "sweep", "reset",
        "design", "task").  A user's pose must be finite and within
        :func:`~app.state.pose.pose_ranges`, else ValueError and nothing changes.
        """
        self._move(self._checked(pose, source), actuators, source, known)

    def set_command(self, command, *, source: str = "user") -> None:
        """Move the platform to the pose that ``command`` (6,) gives in the tool frame (see
        :meth:`set_tool`; the platform pose itself without a tool).  A user's command is
        checked as :meth:`set_pose` checks a pose (the slider ranges)."""
        command = self._checked(command, source)
        pose = command if self.tool is None else platform_from_commands(self.tool, command)
        self._move(pose, None, source)

    def _checked(self, values, source: str) -> np.ndarray:
        """``values`` as a pose (6,); ValueError unless finite and, from a user, within the
        slider ranges."""
        pose = np.array(values, dtype=float)
        if pose.shape != (6,) or not np.all(np.isfinite(pose)):
            raise ValueError("pose values must be finite numbers")
        if source == "user":
            ranges = pose_ranges(self.design)
            bad = (pose < ranges[:, 0]) | (pose > ranges[:, 1])
            if bad.any():
                shown = pose_to_display(ranges.T).T
                k = int(np.flatnonzero(bad)[0])
                names = ("x", "y", "z", "roll", "pitch", "yaw")
                raise ValueError(f"{names[k]} must lie within {shown[k, 0]:g} .. {shown[k, 1]:g}")
        return pose

    def _move(self, pose: np.ndarray, actuators, source: str, known=None) -> None:
        with self.changing():
            if source in _STOPS_DEMO and self.demo_player.running:
                self.stop_demo(_STOPS_DEMO[source])
            if source != "replay" and self.replay_player.running:
                self.pause("the pose was changed")
            if source != "task" and self.task_player.running:
                self.stop_task("the pose was changed")
            self.simulation.pose_changed(source)
            self.pose_state = PoseState.of(self.design, pose, actuators, known)
            if self.sampling:
                self._record()
            self._emit("pose", source)
            if source in MOTIONS:
                self._readouts.request()
                self._settled.request(MOTION_SETTLE_INTERVAL, background=True)
            else:
                self._emit("readout", source)
                self._settled.request()

    def reset_position(self) -> None:
        """Put the platform at (0, 0, stroke, 0, 0, 0)."""
        with self.changing():
            self.say("Resetting platform position")
            self.set_pose(self.design.reset_pose, source="reset")

    # ------------------------------------------------------------ construction
    def change_construction(self, field: str, value: float, *, keep_geometry: bool = True) -> None:
        """Set one construction parameter (mm); ValueError with the core's message if the
        result is not a valid design (nothing changes then).

        A design with a leg geometry keeps it (``keep_geometry``: its parts stay, the parts
        it leaves out follow the radii, see :meth:`Design.with_changes`), or a radius change
        resets it to the thesis design of the new radii (the stroke leaves it as it is).
        """
        if field not in _CONSTRUCTION:
            raise ValueError(f"unknown construction parameter {field!r}")
        changes = {field: float(value)}
        reset = not keep_geometry and self.design.geometry is not None and field != "stroke"
        if reset:
            changes["geometry"] = None
        design = self.design.with_changes(**changes)
        with self.changing():
            self.set_design(design)
            line = f"{_CONSTRUCTION[field]} changed to: {float(value):g} mm"
            if reset:
                line += "; the leg geometry was reset to the thesis design of the radii"
            self.say(line)

    def open_design(self, name: str, design: Design) -> None:
        """Apply the design of the design file ``name`` (shown only as text) and say so."""
        with self.changing():
            self.set_design(design)
            geometry = "the thesis geometry" if design.is_nominal else "with its own leg geometry"
            self.say(
                f"Design file {name} opened: inner radius {design.inner_radius:g} mm, outer "
                f"radius {design.outer_radius:g} mm, max stroke {design.stroke:g} mm, {geometry}"
            )

    def set_design(self, design: Design) -> None:
        """Change the construction; the pose is kept within the new pose ranges."""
        with self.changing():
            if design == self.design:
                return
            ranges = pose_ranges(design)
            pose = np.clip(self.pose, ranges[:, 0], ranges[:, 1])
            self.pose_state = PoseState.of(design, pose)
            self._emit("design")
            self.set_pose(pose, source="design")
            if self.demo_player.running:
                self._restart_demo()

    # ------------------------------------------------------------ tool frame
    def set_tool(self, tool: ToolFrame | None) -> None:
        """Set the tool frame of the pose sliders, the readouts and saved recordings (None,
        or a frame that is all zero, for none).  The platform stays where it is: the
        sliders then show its pose in the new frame."""
        if tool is not None and not isinstance(tool, ToolFrame):
            raise ValueError(f"tool must be a ToolFrame or None, got {type(tool).__name__}")
        if tool is not None and tool.is_identity:
            tool = None
        with self.changing():
            if tool == self.tool:
                return
            self.tool = tool
            self.say(f"Tool frame set: {tool_text(tool)}" if tool else "Tool frame cleared")
            self._emit("tool")

    # ------------------------------------------------------------ load
    @property
    def massprops(self):
        """The SI mass properties of the load for the current design."""
        design, load, built = self._massprops
        if design != self.design or load != self.load:
            self._massprops = (self.design, self.load, self.load.build(self.design))
        return self._massprops[2]

    def set_load(self, field: str, value) -> None:
        """Change one mass input (see :class:`~app.state.load.MassInputs`); ValueError with
        the core's message when the result is not valid."""
        candidate = self.load.changed(field, value, self.design)
        with self.changing():
            self.load = candidate
            self.say(f"{LOAD_LABELS[field][0]} changed to: {getattr(candidate, field)}")
            self._emit("load")
            self._settled.request()

    # ------------------------------------------------------------ stiffness
    def set_stiffness(self, field: str, value) -> None:
        """Change one actuator stiffness (see :class:`~app.state.stiffness.StiffnessInputs`);
        ValueError naming the field when the value is not valid (nothing changes then)."""
        candidate = self.stiffness.changed(field, value)
        with self.changing():
            self.stiffness = candidate
            label, unit, _ = STIFFNESS_LABELS[field]
            self.say(f"{label} changed to: {getattr(candidate, field):g} {unit}")
            self._emit("stiffness")

    @property
    def platform_load(self) -> PlatformLoad:
        """The weight of the load's platform and payload (SI) for the current design."""
        massprops = self.massprops
        if self._platform_load is None or self._platform_load[0] is not massprops:
            self._platform_load = (massprops, PlatformLoad.weight(massprops))
        return self._platform_load[1]

    @property
    def stiffness_readout(self) -> StiffnessReadout:
        """The stiffness readout of the current pose under :attr:`platform_load`, computed
        once per pose, load and actuator stiffnesses (:func:`~app.state.stiffness.readout_of`)."""
        key = (self.pose_state, self.platform_load, self.stiffness)
        cached = self._readout
        if cached is None or any(a is not b for a, b in zip(cached[0], key, strict=True)):
            self._readout = cached = (key, readout_of(*key))
        return cached[1]

    # ------------------------------------------------------------ workspace
    def set_workspace(self, design: Design, workspace: PositionWorkspace) -> None:
        """Share a computed constant-orientation workspace of ``design``."""
        with self.changing():
            self.workspace, self.workspace_design = workspace, design
            self._emit("workspace")

    # ------------------------------------------------------------ recording
    def start_sampling(self) -> None:
        """Record every pose change from now on; ValueError when the recording is full."""
        with self.changing():
            if self.recording.full:
                raise ValueError(f"{MAX_SAMPLES:,} samples held; save and clear the data first")
            if not self.sampling:
                self.sampling, self._t0 = True, None
                self.say("Start sampling data")
                self._emit("recording")

    def stop_sampling(self) -> None:
        with self.changing():
            if self.sampling:
                self.sampling = False
                self.say(f"Stop sampling data ({len(self.recording)} samples held)")
                self._emit("recording")

    def _record(self) -> None:
        now = self._clock()
        if self._t0 is None:
            # Times continue from the last sample held, so a file's times never go back.
            last = self.recording.last_time
            self._t0 = now - (last + 1.0 / DEMO_RATE if last is not None else 0.0)
        if not self.recording.add(now - self._t0, self.pose, self.actuators):
            self.sampling = False
            self.warn(
                "Recording full",
                f"{MAX_SAMPLES:,} samples held: sampling stopped, nothing was dropped",
            )
        self._emit("recording")

    def clear_recording(self) -> None:
        with self.changing():
            n = len(self.recording)
            self.recording.clear()
            self._t0 = None
            self.say(f"Data cleared ({n} samples removed)")
            self._emit("recording")

    def file_name_for(self, name: str) -> str:
        """The file name ``name`` gives (".ikd" added); ValueError for a name no file can have."""
        name = str(name).strip()
        if not name or any(c in name for c in _BAD_NAME_CHARS) or name in (".", ".."):
            raise ValueError(f"{name!r} cannot name a file; keeping {self.file_name!r}")
        return name if name.lower().endswith(".ikd") else name + ".ikd"

    def set_file_name(self, name: str) -> str:
        """Name the file that Save downloads (see :meth:`file_name_for`); returns the name."""
        name = self.file_name_for(name)
        with self.changing():
            self.file_name = name
            self.say(f"Data filename changed to: {name}")
            self._emit("file")
        return name

    def ikd_bytes(self) -> bytes:
        """The recorded samples as the bytes of an ``.ikd`` file; with a tool set, its
        x .. yaw columns hold the commands in the tool frame (the ``# tool:`` line)."""
        with self.lock:
            rows = self.recording.rows()
            if self.tool is not None and len(rows):
                commands = commands_from_platform(self.tool, self.recording.poses)
                rows[:, 1:7] = pose_to_display(commands)
            return format_ikd(self.design, rows, self.tool).encode("utf-8")

    # ------------------------------------------------------------ demonstration
    @property
    def demo_running(self) -> bool:
        return self.demo_player.running

    def start_demo(self) -> bool:
        """Start smooth random motions; False (and a warning) if it cannot start here."""
        with self.changing():
            if self.demo_player.running:
                return True
            if self.replay_player.running:
                self.pause("demonstration")
            self.simulation.pause("demonstration")
            try:
                self._demo = DemoMotion(self.design, self.pose, self._rng)
            except DemoStuck as exc:
                self.warn("Demonstration not started", str(exc))
                return False
            self.say("Start demonstration")
            if self._demo.returning:
                self.say("Demonstration: walking back into the workspace first")
            self.demo_player.start()
            self._emit("demo")
            return True

    def stop_demo(self, why: str = "") -> None:
        """Stop the demonstration (nothing if it is not running)."""
        with self.changing():
            if not self.demo_player.running:
                return
            self.demo_player.stop()
            self._demo = None
            self.say("Stop demonstration" + (f" ({why})" if why else ""))
            self._emit("demo")

    def _restart_demo(self) -> None:
        try:
            self._demo = DemoMotion(self.design, self.pose, self._rng)
        except DemoStuck as exc:
            self.stop_demo(str(exc))
            self.warn("Demonstration stopped", str(exc))
            return
        if self._demo.returning:
            self.say("Demonstration: walking back into the workspace")
        self.demo_player.start()

    def _demo_frame(self, t: float) -> bool:
        try:
            pose = self._demo.pose_at(t)
        except DemoStuck as exc:
            self.stop_demo(str(exc))
            self.warn("Demonstration stopped", str(exc))
            return False
        self.set_pose(pose, source="demo")
        return True

    # ------------------------------------------------------------ replay
    @property
    def replay_playing(self) -> bool:
        return self.replay_player.running

    def open_replay(self, name: str, data: IKDData) -> list[str]:
        """Open a recording for replay: its construction (leg geometry included) and its
        tool frame are applied if they differ, the platform goes to its first sample.
        Returns the notes to show; ValueError for a file without samples."""
        motion = ReplayMotion(name, data)
        with self.changing():
            self.pause("new file")
            notes = []
            design = data.design()
            if design != self.design:
                self.set_design(design)
                notes.append(
                    f"The file's construction was applied: inner radius {design.inner_radius:g}"
                    f" mm, outer radius {design.outer_radius:g} mm, max stroke "
                    f"{design.stroke:g} mm"
                    + ("." if design.is_nominal else ", with its own leg geometry.")
                )
            tool = data.tool if data.tool is not None and not data.tool.is_identity else None
            if tool is not None and tool != self.tool:
                self.set_tool(tool)
                notes.append(
                    f"The file's tool frame was applied ({tool_text(tool)}): the pose "
                    "sliders show its commands."
                )
            from_ik = actuators_to_display(inverse_kinematics(design, motion.poses))
            gap = float(np.max(np.abs(from_ik - data.samples[:, 7:13])))
            if gap > ACTUATOR_TOL:
                notes.append(
                    "The file's actuator columns differ from the inverse kinematics of its "
                    f"poses by up to {gap:.3g} (deg or mm); the poses are replayed."
                )
            self.replay = motion
            self._show_sample(0)
            self.say(f"Opened {name}: {len(motion.times)} samples over {motion.duration:.2f} s")
            for note in notes:
                self.say(note)
            self._emit("replay", detail=notes)
            return notes

    def _show_sample(self, index: int) -> None:
        self.replay_index = int(index)
        self.set_pose(self.replay.poses[self.replay_index], source="replay")
        self._emit("replay")

    def play(self) -> None:
        """Play from the sample shown (from the start when at the end), at recorded speed."""
        with self.changing():
            if self.replay is None or self.replay_player.running:
                return
            if self.demo_player.running:
                self.stop_demo("replay")
            self.simulation.pause("replay")
            if self.replay_index >= self.replay.last:
                self._show_sample(0)
            self.say(
                f"Replay of {self.replay.name} from {self.replay.times[self.replay_index]:.2f} s"
            )
            self.replay_player.start(offset=float(self.replay.times[self.replay_index]))
            self._emit("replay")

    def pause(self, why: str = "") -> None:
        """Stop playing; the platform stays at the sample shown."""
        with self.changing():
            if not self.replay_player.running:
                return
            self.replay_player.stop()
            self.say("Replay paused" + (f" ({why})" if why else ""))
            self._emit("replay")

    def seek(self, t: float) -> None:
        """Show the last sample at or before time ``t`` (s from the file's start)."""
        with self.changing():
            if self.replay is None or not math.isfinite(t):
                return
            index = self.replay.index_at(t)
            playing = self.replay_player.running
            self._show_sample(index)
            if playing:
                self.replay_player.start(offset=float(self.replay.times[index]))

    def _replay_frame(self, t: float) -> bool:
        index = self.replay.index_at(t)
        if index > self.replay_index:
            self._show_sample(index)
        return self.replay_index < self.replay.last

    def _replay_ended(self) -> None:
        self.say(f"Replay of {self.replay.name} finished")
        self._emit("replay")

    # ------------------------------------------------------------ task replay
    @property
    def task_playing(self) -> bool:
        return self.task_player.running

    def play_task(self, motion: TaskMotion) -> None:
        """Move the platform through the poses of a design task at its times (pose source
        "task"), then to the pose ``motion.end``; any other pose change stops it."""
        with self.changing():
            self.stop_task("restarted")
            self.task_motion = motion
            self.say(
                f"Task replay ({motion.task.name}): {len(motion.times)} poses over "
                f"{motion.duration:.1f} s"
            )
            self._show_task_pose(0)
            self.task_player.start()
            self._emit("task")

    def stop_task(self, why: str = "") -> None:
        """Stop the task's replay; the platform stays where it is."""
        with self.changing():
            if not self.task_player.running:
                return
            self.task_player.stop()
            self.say("Task replay stopped" + (f" ({why})" if why else ""))
            self._emit("task")

    def _show_task_pose(self, index: int) -> None:
        self.task_index = int(index)
        self.set_pose(self.task_motion.poses[self.task_index], source="task")

    def _task_frame(self, t: float) -> bool:
        index = self.task_motion.index_at(t)
        if index > self.task_index:
            self._show_task_pose(index)
        return self.task_index < self.task_motion.last

    def _task_ended(self) -> None:
        motion = self.task_motion
        self._show_task_pose(motion.end)
        self.say(f"Task replay ({motion.task.name}) finished; showing pose {motion.end}")
        self._emit("task")

    # ------------------------------------------------------------ every motion
    def stop_motion(self, why: str = "") -> None:
        """Stop whatever moves the platform: the demonstration and every playback."""
        with self.changing():
            self.stop_demo(why)
            self.pause(why)
            self.stop_task(why)
            self.simulation.pause(why)

    # ------------------------------------------------------------ closing
    def close(self) -> None:
        """Stop every player and timed call; the session ignores everything after this."""
        with self.lock:
            self.closed = True
            self.demo_player.stop()
            self.replay_player.stop()
            self.task_player.stop()
            self.simulation.player.stop()


def tool_text(tool: ToolFrame) -> str:
    """A tool frame for the log: TCP and pivot (mm), orientation (degrees)."""
    shown = tool.to_display()

    def triple(values) -> str:
        return "(" + ", ".join(f"{v:g}" for v in values) + ")"

    return (
        f"TCP {triple(shown[:3])} mm, orientation {triple(shown[3:])} deg, "
        f"pivot {triple(tool.pivot)} mm"
    )
