"""The Run tab of the Simulate mode: a motion tracked by a controller on the MuJoCo model.

The motion is a trajectory spec (the ``hybridpm simulate --trajectory`` forms, about the
reset pose), the recording of the Record tab or the file opened in the Replay tab; the
controller, its gains, the effort limits and the sensor noise are set here, and the load is
the session's (the Dynamics tab).  *Run* builds the core's
:class:`~hybridpm.dynamics.simulate.Simulation` and steps it in chunks in a background job
(never holding the session lock), with progress and *Cancel*; its result goes to the
session's simulation playback (:class:`~app.state.simulation.SimulationPlayback`), which
the Watch tab plays and charts.  *Export MuJoCo model* downloads the model file.

MuJoCo's warning handler is process-wide and swapped while a simulation steps, so one
simulation runs at a time in the server (:data:`MUJOCO`); a run that has to wait says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import viser

from hybridpm.dynamics.massprops import MassProperties
from hybridpm.dynamics.mjcf import build_model
from hybridpm.dynamics.simresult import SimulationResult
from hybridpm.dynamics.simulate import CONTROLLERS, DEFAULT_KD, DEFAULT_KP, Simulation
from hybridpm.kinematics.trajectory import Trajectory, from_samples
from hybridpm.kinematics.trajectory_spec import DEFAULT_SAMPLES, parse_spec
from hybridpm.model.design import Design
from hybridpm.model.units import DEFAULT_LENGTH_UNIT, actuators_from_display

from ..jobs import Turn
from ..text import code_block, plain
from .dynamics import MAX_SAMPLES, check_samples, recorded_trajectory
from .running import RunView

#: One simulation at a time in the process: MuJoCo's warning handler is process-wide.
MUJOCO = Turn()
MOTIONS = ("Trajectory spec", "Recording", "Replay file")
#: Control steps simulated between two progress reports (and cancellation checks).
CHUNK = 250
#: Longest motion simulated in the app (s): its series are held for playback and charts.
MAX_SECONDS = 60.0
#: Spec kinds that read files on the server, refused in the browser.
FILE_KINDS = ("file", "csv")
SPEC_FORMS = [
    "rest:T",
    "quintic:X,Y,Z,R,P,W:T",
    "quintic:X,Y,Z,R,P,W:X,Y,Z,R,P,W:T",
    "circle:RADIUS:PERIOD[:TURNS]",
    "sine:COORD:AMPL:FREQ:T",
]
INTRO = (
    "Track a motion with a controller on the design's MuJoCo model, with the load of the "
    "Dynamics tab; watch the run and its charts in the Watch tab. Spec motions are about "
    "the reset pose (mm, degrees, seconds), as in `hybridpm simulate --trajectory`:"
)
WAITING = (
    "**Waiting**: another simulation is running on this server (one runs at a time); this "
    "one starts when it ends. *Cancel* gives up."
)


@dataclass
class Request:
    """One run's inputs, taken when *Run* is pressed; ``waiting`` is set by its job."""

    label: str
    design: Design
    massprops: MassProperties
    trajectory: Trajectory
    options: dict
    notes: list = field(default_factory=list)
    waiting: bool = False


def simulate(request: Request, progress) -> SimulationResult:
    """Run ``request`` on the core's Simulation in chunks of :data:`CHUNK` once it is
    :data:`MUJOCO`'s turn; ``progress(done, total)`` raising Cancelled stops it."""

    def waiting() -> None:
        request.waiting = True
        progress(0.0, 1.0)

    with MUJOCO.hold(waiting):
        request.waiting = False
        progress(0.0, 1.0)
        sim = Simulation(request.design, request.massprops, request.trajectory, **request.options)
        while not sim.done:
            sim.step(CHUNK)
            progress(sim.progress, 1.0)
        return sim.result()


class SimulateView(RunView):
    """The motion, the controller, *Run*, *Cancel*, the progress, the status and *Export*.

    Attributes
    ----------
    request : Request or None
        The inputs of the last run started.
    """

    title = "Run"
    icon = viser.Icon.ROBOT
    what = "Simulation"
    refusal = "Not simulated"

    def build(self) -> None:
        gui = self.gui
        gui.add_markdown(INTRO + "\n\n" + code_block(SPEC_FORMS))
        with gui.add_folder("Motion"):
            self.motion = gui.add_dropdown("Motion", MOTIONS, initial_value=MOTIONS[0])
            self.spec = gui.add_text(
                "Trajectory spec", "circle:200:2", hint="one of the forms above; no file: or csv:"
            )
            self.bind.on_change(self.motion, self._show_spec)
            self.samples = gui.add_number(
                "Samples",
                DEFAULT_SAMPLES,
                step=1,
                hint=f"samples of the reference motion, 2 to {MAX_SAMPLES:,}",
            )
        with gui.add_folder("Controller"):
            self.controller = gui.add_dropdown(
                "Controller", CONTROLLERS, initial_value=CONTROLLERS[0]
            )
            self.kp = gui.add_number(
                "kp (1/s²)",
                DEFAULT_KP,
                step=1.0,
                hint="position gain, scaled by the inertia factors",
            )
            self.kd = gui.add_number(
                "kd (1/s)", DEFAULT_KD, step=1.0, hint="rate gain, scaled likewise"
            )
            self.max_torque = gui.add_number(
                "Max torque (N m)", 0.0, step=1.0, hint="motor torque limit; 0 for none"
            )
            self.max_force = gui.add_number(
                "Max force (N)", 0.0, step=1.0, hint="piston force limit; 0 for none"
            )
            self.position_noise = gui.add_vector2(
                "Position noise (deg, mm)",
                (0.0, 0.0),
                step=0.001,
                hint="standard deviation of the motor and piston readings",
            )
            self.rate_noise = gui.add_vector2(
                "Rate noise (deg/s, mm/s)",
                (0.0, 0.0),
                step=0.01,
                hint="standard deviation of the measured motor and piston rates",
            )
            self.seed = gui.add_number("Noise seed", 0, step=1, min=0)
        self.autoplay = gui.add_checkbox(
            "Play when done", True, hint="play the run back once it ends"
        )
        self.add_run_controls(simulate, "simulation")
        self.export_button = gui.add_button(
            "Export MuJoCo model",
            icon=viser.Icon.DOWNLOAD,
            hint="the MJCF file of this design, load and effort limits (SI units)",
        )
        self.bind.on_click(self.export_button, self.export)

    # ------------------------------------------------------------ inputs
    def _show_spec(self) -> None:
        self.spec.visible = self.motion.value == MOTIONS[0]

    def trajectory(self) -> tuple[str, Trajectory, list[str]]:
        """The chosen motion: (label, trajectory, notes); ValueError says what is wrong."""
        state, kind = self.state, self.motion.value
        n = check_samples(self.samples.value)
        if kind == "Recording":
            return (
                f"the recording ({len(state.recording)} samples)",
                recorded_trajectory(state.recording, n),
                [],
            )
        if kind == "Replay file":
            motion = state.replay
            if motion is None:
                raise ValueError("no file is open: open an .ikd file in the Replay tab first")
            return motion.name, from_samples(motion.times, motion.poses, n), []
        spec = str(self.spec.value).strip()
        if spec.partition(":")[0] in FILE_KINDS:
            raise ValueError(
                f"{spec!r}: file: and csv: specs read files on the server; open the file in "
                "the Replay tab and choose Replay file"
            )
        traj, notes = parse_spec(spec, state.design, n, DEFAULT_LENGTH_UNIT)
        return spec, traj, notes

    def limits(self) -> dict:
        """max_torque and max_force from their boxes (0 for none); ValueError if negative."""
        out = {}
        for name, handle in (("max_torque", self.max_torque), ("max_force", self.max_force)):
            value = float(handle.value)
            if not value >= 0:
                raise ValueError(
                    f"{handle.label} must be at least 0 (0 for no limit), got {value:g}"
                )
            out[name] = value if value > 0 else math.inf
        return out

    def options(self) -> dict:
        """The Simulation's keyword arguments from the controller boxes; ValueError names a
        bad one (the core checks the gains)."""
        noise = {}
        for name, handle in (
            ("position_noise", self.position_noise),
            ("rate_noise", self.rate_noise),
        ):
            angle, length = (float(v) for v in handle.value)
            if not (math.isfinite(angle) and math.isfinite(length) and angle >= 0 and length >= 0):
                raise ValueError(
                    f"{handle.label} must be finite and at least 0, got {angle:g}, {length:g}"
                )
            noise[name] = actuators_from_display([angle] * 3 + [length] * 3)
        seed = self.seed.value
        if isinstance(seed, bool) or not float(seed).is_integer() or seed < 0:
            raise ValueError(f"Noise seed must be a whole number >= 0, got {seed!r}")
        return {
            "controller": self.controller.value,
            "kp": float(self.kp.value),
            "kd": float(self.kd.value),
            **self.limits(),
            **noise,
            "seed": int(seed),
            "length_unit": DEFAULT_LENGTH_UNIT,
        }

    def make_request(self) -> Request:
        """The run the inputs describe; ValueError names the bad input."""
        label, traj, notes = self.trajectory()
        duration = float(traj.times[-1] - traj.times[0])
        if duration > MAX_SECONDS:
            raise ValueError(
                f"the motion lasts {duration:.4g} s; the app simulates at most {MAX_SECONDS:g} s "
                "(the hybridpm simulate command takes longer ones)"
            )
        options = self.options()
        return Request(
            f"{label}, {options['controller']}",
            self.state.design,
            self.state.massprops,
            traj,
            options,
            notes,
        )

    # ------------------------------------------------------------ running
    def running_text(self, request: Request) -> str:
        return WAITING if MUJOCO.busy else f"**Simulating** {plain(request.label)} ..."

    def _on_progress(self, fraction: float) -> None:
        request = self.request
        if request is None or not self.job.busy:
            return
        self.progress.value = 100.0 * fraction
        self.status.content = (
            WAITING
            if request.waiting
            else f"**Simulating** {plain(request.label)}: {100 * fraction:.0f} %"
        )

    def _done(self, args, result: SimulationResult) -> None:
        (request,) = args
        state = self.state
        self._idle()
        lines = [
            f"**Simulated** {plain(request.label)}: {result.duration:.4g} s, "
            f"{result.realtime_factor:.3g}x real time."
        ]
        lines += [plain(note) for note in request.notes]
        if not result.complete:
            lines.append("**Warning**: the simulation diverged; its samples up to then are shown.")
        self.status.content = "\n\n".join(lines)
        state.say(
            f"Simulation of {request.label}: max error {result.max_position_error:.4g} mm, "
            f"{len(result.events)} event(s)" + ("" if result.complete else ", diverged")
        )
        for note in request.notes:
            state.say(note)
        if not result.complete:
            state.warn(
                "Simulation diverged",
                next(e.message for e in result.events if e.kind == "diverged"),
            )
        state.simulation.open(result, request.design, request.label)
        if self.autoplay.value:
            state.simulation.play()

    # ------------------------------------------------------------ export
    def export(self) -> bool:
        """Download the MuJoCo model of the design with the session's load and the effort
        limits; False (and a message) when it cannot be built."""
        state, design = self.state, self.state.design
        try:
            model = build_model(design, state.massprops, DEFAULT_LENGTH_UNIT, **self.limits())
        except ValueError as exc:
            state.warn("MuJoCo model not exported", str(exc))
            return False
        name = f"hybridpm-{design.inner_radius:g}-{design.outer_radius:g}-{design.stroke:g}.xml"
        data = model.to_bytes()
        self.ctx.surface.download(name, data)
        state.say(f"MuJoCo model exported: {name} ({len(data):,} bytes)")
        return True
