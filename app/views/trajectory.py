"""The Trajectory tab: a trajectory CSV in, checked before it runs, and setpoints out.

*Open trajectory CSV* reads a time-stamped trajectory
(:func:`hybridpm.io.trajectorycsv.parse_trajectory_csv`: a header naming every column with
its unit; at most :data:`MAX_BYTES` and :data:`MAX_LINES` lines) and checks it against the
limits and singularities (:func:`hybridpm.analysis.trajectory_check.check_trajectory`) in
a background job: the status says it is fine or names the first bad sample, its time and
the reasons.  With a tool frame set (the Tool tab) the file's poses are the tool's
commands, as the pose sliders are; a change of the tool or the construction checks it
again.  *Play on the mechanism* opens it as a replay (the Replay tab shows and controls it).

*Export setpoints* resamples the imported trajectory, the Record tab's recording or the
Replay tab's file at a chosen rate (:func:`hybridpm.kinematics.setpoints.setpoints`: each
in the frame it was given in, interpolated there), checks the setpoints and downloads them
as CSV (:func:`hybridpm.io.trajectorycsv.format_setpoints`): readings, offsets included,
and optionally their rates.  Setpoints that fail the check are not downloaded unless
*Export even if the check fails* is ticked.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import viser

from hybridpm.analysis.trajectory_check import TrajectoryCheck, check_trajectory
from hybridpm.io.ikd import IKDData, sample_rows
from hybridpm.io.trajectorycsv import HEADER, format_setpoints, parse_trajectory_csv
from hybridpm.kinematics.inverse import inverse_kinematics
from hybridpm.kinematics.setpoints import setpoints
from hybridpm.kinematics.trajectory import Trajectory, from_samples
from hybridpm.model.design import Design
from hybridpm.model.toolframe import ToolFrame, commands_from_platform, platform_from_commands

from ..jobs import Job
from ..text import code_block, plain
from .base import View

#: Largest trajectory file accepted (bytes) and most lines read from it.
MAX_BYTES = 50 * 2**20
MAX_LINES = 200_000
#: Most setpoints one export makes (a CSV of some 100 MB).
MAX_SETPOINTS = 1_000_000
DEFAULT_RATE = 1000.0
SOURCES = ("Imported trajectory", "Recording", "Replay file")
INTRO = (
    "A time-stamped trajectory as CSV: a header naming every column with its unit, in any "
    "order (time s or ms; x, y, z mm, cm or m; roll, pitch, yaw deg or rad), one sample a "
    "row, times never decreasing. With a tool set in the Tool tab the poses are the tool's "
    "commands. For example:"
)


def platform_poses(poses: np.ndarray, tool: ToolFrame | None) -> np.ndarray:
    """Platform poses (N, 6) of poses given as platform poses or as commands in ``tool``."""
    return poses if tool is None else platform_from_commands(tool, poses).reshape(-1, 6)


def read_csv_bytes(content: bytes) -> tuple[np.ndarray, np.ndarray]:
    """Times (N,) and poses (N, 6) (mm, radians) of an uploaded trajectory file; ValueError
    names the line and column at fault, or the size."""
    if len(content) > MAX_BYTES:
        raise ValueError(
            f"{len(content) / 2**20:.1f} MB, more than the {MAX_BYTES // 2**20} MB accepted"
        )
    lines = content.count(b"\n") + 1
    if lines > MAX_LINES + 1:
        raise ValueError(
            f"{lines:,} lines; the app reads at most {MAX_LINES:,} (hybridpm check-trajectory "
            "and setpoints take longer files)"
        )
    try:
        text = bytes(content).decode("utf-8")
    except UnicodeDecodeError as exc:
        line = content[: exc.start].count(b"\n") + 1
        raise ValueError(f"line {line}: not UTF-8 text") from None
    return parse_trajectory_csv(text, "mm")


@dataclass(frozen=True)
class Imported:
    """A checked trajectory: ``name`` (as uploaded), ``times`` (N,) and ``poses`` (N, 6) as
    in the file (mm, radians; commands when ``tool`` is set), checked with ``design`` and
    ``tool``."""

    name: str
    times: np.ndarray
    poses: np.ndarray
    design: Design
    tool: ToolFrame | None
    check: TrajectoryCheck


def read_and_check(name: str, source, design: Design, tool, progress) -> Imported:
    """Read ``source`` (the bytes of a file, or times and poses already read) and check it."""
    times, poses = read_csv_bytes(source) if isinstance(source, bytes) else source
    progress(1, 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        check = check_trajectory(design, times, platform_poses(poses, tool))
    return Imported(name, times, poses, design, tool, check)


def check_text(check: TrajectoryCheck, samples: int) -> str:
    """The check's verdict as markdown: passed, or the first bad sample and why."""
    least = (
        f"least inverse condition number {check.min_conditioning:.3g} at "
        f"t = {check.min_conditioning_time:.6g} s"
    )
    if check.ok:
        return (
            "**Check passed**: every sample within the limits and away from singularities "
            f"({least})."
        )
    reasons = "; ".join(plain(r) for r in check.reasons)
    return (
        f"**Check failed** at sample {check.first_bad + 1} of {samples:,}, "
        f"t = {check.time:.6g} s: {reasons}. {check.bad_samples:,} bad samples; {least}."
    )


@dataclass(frozen=True)
class Export:
    """One setpoint export's inputs: where the motion comes from, the file name, the motion
    (poses in the frame of ``tool``) and the options."""

    label: str
    name: str
    design: Design
    trajectory: Trajectory
    tool: ToolFrame | None
    rate: float
    velocities: bool
    anyway: bool


def make_setpoints(request: Export, progress):
    """(setpoints, check, CSV text or None when the check fails and the export is not
    forced)."""
    sp = setpoints(request.design, request.trajectory, request.rate, request.tool)
    progress(1, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        check = check_trajectory(request.design, sp.times, sp.poses)
    progress(2, 3)
    if not (check.ok or request.anyway):
        return sp, check, None
    rates = sp.velocities if request.velocities else None
    return sp, check, format_setpoints(sp.times, sp.positions, rates)


def file_stem(name: str, fallback: str) -> str:
    """A file name's stem with only safe characters (for a download name)."""
    stem = name.replace("\\", "/").rsplit("/", 1)[-1].rsplit(".", 1)[0]
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem).strip("._")
    return stem or fallback


class TrajectoryView(View):
    """``Open trajectory CSV``, the status, ``Play on the mechanism`` and the setpoint
    export (``Source``, ``Rate (Hz)``, ``With velocities``, ``Export even if the check
    fails``, ``Export setpoints``).

    Attributes
    ----------
    imported : Imported or None
        The trajectory last read and checked.
    """

    title = "Trajectory"
    icon = viser.Icon.ROUTE

    def build(self) -> None:
        gui = self.gui
        self.imported: Imported | None = None
        #: The latest trajectory asked for: (name, bytes or (times, poses)).
        self._request: tuple[str, object] | None = None
        gui.add_markdown(INTRO + "\n\n" + code_block([HEADER, "0.0,0,0,2000,0,0,0"]))
        self.upload = gui.add_upload_button(
            "Open trajectory CSV",
            icon=viser.Icon.FILE_UPLOAD,
            mime_type=".csv,text/csv,text/plain",
            hint=f"a trajectory CSV (at most {MAX_BYTES // 2**20} MB, {MAX_LINES:,} lines)",
        )
        self.bind.on_upload(self.upload, self._on_upload)
        self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
        self.status = gui.add_markdown("No trajectory opened.")
        self.play_button = gui.add_button(
            "Play on the mechanism",
            icon=viser.Icon.PLAYER_PLAY,
            disabled=True,
            hint="open it as a replay and play it (the Replay tab controls it)",
        )
        self.bind.on_click(self.play_button, self.play)
        with gui.add_folder("Setpoints"):
            self.source = gui.add_dropdown("Source", SOURCES, initial_value=SOURCES[0])
            self.rate = gui.add_number(
                "Rate (Hz)", DEFAULT_RATE, min=0.001, step=1.0, hint="setpoints per second"
            )
            self.velocities = gui.add_checkbox(
                "With velocities", False, hint="add the actuator rates (deg/s, mm/s)"
            )
            self.anyway = gui.add_checkbox(
                "Export even if the check fails",
                False,
                hint="setpoints outside the limits or near a singularity are not safe to run",
            )
            self.export_button = gui.add_button("Export setpoints", icon=viser.Icon.DOWNLOAD)
            self.bind.on_click(self.export_button, self.export)
            self.export_status = gui.add_markdown("")
        self.job = Job(
            self.ctx.scheduler,
            self.state.owner,
            read_and_check,
            self._checked,
            self._refused,
            on_progress=self._on_progress,
            name="trajectory",
        )
        self.export_job = Job(
            self.ctx.scheduler,
            self.state.owner,
            make_setpoints,
            self._exported,
            self._export_failed,
            name="setpoints",
        )
        for kind in ("design", "tool"):
            self.on(kind, lambda _: self._recheck())

    # ------------------------------------------------------------ import and check
    def _on_upload(self) -> None:
        uploaded = self.upload.value
        self.open_file(uploaded.name, uploaded.content)

    def open_file(self, name: str, content: bytes) -> None:
        """Read and check the bytes of a trajectory file in the background."""
        self._start(name, bytes(content))

    def _start(self, name: str, source) -> None:
        self._request = (name, source)
        self.progress.value = 0.0
        self.progress.visible = True
        self.job.start(name, source, self.state.design, self.state.tool)

    def _recheck(self) -> None:
        if self._request is not None:
            self._start(*self._request)

    def _on_progress(self, fraction: float) -> None:
        self.progress.value = 100.0 * fraction

    def _refused(self, args, exc: Exception) -> None:
        self.progress.visible = False
        name = args[0]
        why = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        kept = "the previous trajectory is kept" if self.imported else "nothing was opened"
        self.state.warn("Invalid trajectory file", f"{name}: {why}; {kept}")
        previous = self.imported
        self._request = (
            None if previous is None else (previous.name, (previous.times, previous.poses))
        )

    def _checked(self, args, imported: Imported) -> None:
        self.progress.visible = False
        self.imported = imported
        self._request = (imported.name, (imported.times, imported.poses))
        self.play_button.disabled = False
        check, n = imported.check, len(imported.times)
        span = float(imported.times[-1] - imported.times[0])
        frame = ", the tool's commands" if imported.tool is not None else ""
        self.status.content = (
            f"**{plain(imported.name)}**: {n:,} samples over {span:.6g} s{frame}.  \n"
            + check_text(check, n)
        )
        verdict = (
            "check passed"
            if check.ok
            else f"check failed at t = {check.time:.6g} s: " + "; ".join(check.reasons)
        )
        self.state.say(f"Trajectory {imported.name}: {n} samples over {span:.6g} s; {verdict}")

    # ------------------------------------------------------------ play
    def play(self) -> bool:
        """Open the imported trajectory as a replay (in the session's design and tool) and
        play it; False when there is none."""
        state, imported = self.state, self.imported
        if imported is None:
            state.warn("Nothing to play", "open a trajectory CSV first")
            return False
        design, tool = state.design, state.tool
        actuators = inverse_kinematics(design, platform_poses(imported.poses, tool))
        rows = sample_rows(imported.times, imported.poses, actuators)
        data = IKDData(design.inner_radius, design.outer_radius, design.stroke, rows, design, tool)
        if not imported.check.ok:
            state.say(
                f"Playing {imported.name} although its check failed at t = "
                f"{imported.check.time:.6g} s"
            )
        state.open_replay(imported.name, data)
        state.play()
        return True

    # ------------------------------------------------------------ setpoints
    def motion(self, source: str) -> tuple[str, str, Trajectory, ToolFrame | None]:
        """(label, file stem, trajectory, its tool frame) of a setpoint source; ValueError
        says why there is none."""
        state = self.state
        if source == "Imported trajectory":
            imported = self.imported
            if imported is None:
                raise ValueError("no trajectory imported: open a trajectory CSV first")
            traj = from_samples(imported.times, imported.poses)
            return imported.name, file_stem(imported.name, "trajectory"), traj, state.tool
        if source == "Recording":
            recording, tool = state.recording, state.tool
            if len(recording) < 2:
                raise ValueError(
                    f"the recording holds {len(recording)} sample(s); record at least 2 with "
                    "Sample data in the Record tab"
                )
            poses = recording.poses
            if tool is not None:
                poses = commands_from_platform(tool, poses)
            return "the recording", "recording", from_samples(recording.times, poses), tool
        replay = state.replay
        if replay is None:
            raise ValueError("no file is open in the Replay tab")
        traj = from_samples(replay.times, replay.data.poses)
        return replay.name, file_stem(replay.name, "replay"), traj, replay.data.tool

    def request(self) -> Export:
        """The export the inputs describe; ValueError names what is wrong."""
        rate = float(self.rate.value)
        if not (math.isfinite(rate) and rate > 0):
            raise ValueError(f"Rate must be a positive number of Hz, got {rate:g}")
        label, stem, traj, tool = self.motion(self.source.value)
        count = math.ceil((traj.times[-1] - traj.times[0]) * rate - 1e-9) + 1
        if count > MAX_SETPOINTS:
            raise ValueError(
                f"{count:,} setpoints at {rate:g} Hz; the app makes at most {MAX_SETPOINTS:,} "
                "(hybridpm setpoints makes more)"
            )
        return Export(
            label,
            f"{stem}-setpoints.csv",
            self.state.design,
            traj,
            tool,
            rate,
            bool(self.velocities.value),
            bool(self.anyway.value),
        )

    def export(self) -> bool:
        """Compute the setpoints in the background and download them; False (and a message)
        when the inputs are refused."""
        try:
            request = self.request()
        except ValueError as exc:
            self._export_refused(str(exc))
            return False
        self.export_status.content = f"**Computing** the setpoints of {plain(request.label)} ..."
        self.export_job.start(request)
        return True

    def _export_refused(self, why: str) -> None:
        self.export_status.content = f"**Not exported**: {plain(why)}."
        self.state.warn("Setpoints not exported", why)

    def _export_failed(self, args, exc: Exception) -> None:
        self._export_refused(str(exc) if isinstance(exc, ValueError) else repr(exc))

    def _exported(self, args, outcome) -> None:
        (request,) = args
        sp, check, text = outcome
        n = len(sp.times)
        if text is None:
            self._export_refused(
                f"the setpoints of {request.label} fail their check at t = {check.time:.6g} s "
                f"({'; '.join(check.reasons)}); tick Export even if the check fails to "
                "download them anyway"
            )
            return
        self.ctx.surface.download(request.name, text.encode("utf-8"))
        verdict = "check passed" if check.ok else f"check failed at t = {check.time:.6g} s"
        self.export_status.content = (
            f"**Exported** {plain(request.name)}: {n:,} setpoints at {request.rate:g} Hz "
            f"({verdict})."
        )
        self.state.say(
            f"Setpoints of {request.label} saved to: {request.name} ({n} at {request.rate:g} Hz, "
            f"{verdict})"
        )
