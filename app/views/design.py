"""The Optimise tab of the Design mode: construction parameters for a task (issue 12).

A task comes from an uploaded file or from the session (:mod:`.design_task`); *Run* calls
:func:`hybridpm.optimize.optimize` in a background job on the server's shared engine
(:mod:`app.shared`: started by the first run, one run at a time, the others wait in line)
with progress and *Cancel* (the result then holds the last finished generation's front).
The front is drawn as a scatter chart of two objectives (the best value against the
designs evaluated for a single objective); a design picked from it is applied to the
construction, and the task is replayed on the mechanism, ending at the design's worst pose.
"""

from __future__ import annotations

import numpy as np
import viser

from hybridpm.engine import Cancelled as LeftTheLine
from hybridpm.optimize import OptimizationResult, SearchProgress, Task, optimize
from hybridpm.optimize.task import DEFAULT_GENERATIONS, DEFAULT_POPULATION, DEFAULT_SEED

from ..jobs import Cancelled, Job
from ..shared import SharedEngine
from ..state.motions import TaskMotion
from ..text import plain
from .base import View
from .charts import placeholder
from .design_front import (
    FRONT_COLOR,
    PICKED_COLOR,
    Run,
    axis_label,
    best_so_far,
    design_option,
    design_text,
    front_chart,
    outcome_text,
    picked_table,
    points_series,
    status_text,
    worst_text,
)
from .design_task import TaskBuilder, describe_task, read_task_file

INTRO = (
    "Construction parameters for a task: open a task file (JSON, schema in docs/optimize.md) "
    "or build one from this session, then *Run*. One optimisation runs at a time on this "
    "server; a run started meanwhile waits in line."
)


def _optimise(run: Run, engine: SharedEngine, progress) -> OptimizationResult | None:
    """The job: wait for the shared engine, then search.  None when cancelled in line."""

    def report(p: SearchProgress) -> None:
        run.latest = p
        run.history.append((p.evaluations, dict(p.best)))
        try:
            progress(p.evaluations, p.total)
        except Cancelled:  # superseded or the session closed: stop the search soon
            run.stop.set()

    def waiting(ahead: int) -> None:
        run.ahead = ahead
        progress(0, 1)

    def starting() -> None:
        run.phase = "starting"
        progress(0, 1)

    try:
        with engine.turn(run.stop.is_set, waiting, starting) as ready:
            run.phase = "running"
            progress(0, 1)
            return optimize(run.task, engine=ready, progress=report, cancel=run.stop)
    except LeftTheLine:
        return None


class DesignView(View):
    """Task (open or build), search settings, *Run* and *Cancel* with progress, the front
    chart, the pick, *Apply to the construction* and *Show worst pose*.

    Attributes
    ----------
    task : Task or None
        The task *Run* optimises.
    run : Run or None
        The last run started.
    result : OptimizationResult or None
        The last result shown.
    shown_fraction : float
        The last progress the job reported (0 to 1).
    """

    title = "Optimise"
    icon = viser.Icon.TARGET

    def build(self) -> None:
        gui = self.gui
        self.task: Task | None = None
        self.run: Run | None = None
        self.result: OptimizationResult | None = None
        self.shown_fraction = 0.0
        gui.add_markdown(INTRO)
        with gui.add_folder("Task"):
            self.upload = gui.add_upload_button(
                "Open task file", icon=viser.Icon.FILE_UPLOAD, hint="JSON, at most 5 MB"
            )
            self.bind.on_upload(self.upload, self._on_upload)
            with gui.add_folder("Build from this session", expand_by_default=False):
                self.builder = TaskBuilder(gui, self.state)
                self.build_button = gui.add_button("Build task", icon=viser.Icon.HAMMER)
                self.bind.on_click(self.build_button, self.build_task)
            self.summary = gui.add_markdown("No task yet.")
        with gui.add_folder("Search"):
            self.population = gui.add_number("Population", DEFAULT_POPULATION, min=4, step=1)
            self.generations = gui.add_number("Generations", DEFAULT_GENERATIONS, min=1, step=1)
            self.seed = gui.add_number("Seed", DEFAULT_SEED, min=0, step=1)
            self.run_button = gui.add_button("Run", icon=viser.Icon.PLAYER_PLAY, disabled=True)
            self.bind.on_click(self.run_button, self.start)
            self.cancel_button = gui.add_button(
                "Cancel", icon=viser.Icon.PLAYER_STOP, disabled=True
            )
            self.bind.on_click(self.cancel_button, self.cancel)
            self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
            self.status = gui.add_markdown("")
        with gui.add_folder("Front"):
            self.x_axis = gui.add_dropdown("x axis", ("-",), visible=False)
            self.y_axis = gui.add_dropdown("y axis", ("-",), visible=False)
            for handle in (self.x_axis, self.y_axis):
                self.bind.on_change(handle, self._draw)
            self.chart = gui.add_uplot(
                placeholder(3),
                ({"label": "-"}, {"label": "-"}, {"label": "-"}),
                title="Pareto front",
                scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                aspect=1.3,
                visible=False,
            )
            self.pick = gui.add_dropdown("Design", ("-",), disabled=True)
            self.bind.on_change(self.pick, self._on_pick)
            self.picked_text = gui.add_markdown("")
            self.apply_button = gui.add_button(
                "Apply to the construction", icon=viser.Icon.CHECK, disabled=True
            )
            self.bind.on_click(self.apply_button, self.apply)
            self.worst_button = gui.add_button(
                "Show worst pose", icon=viser.Icon.ALERT_TRIANGLE, disabled=True
            )
            self.bind.on_click(self.worst_button, self.show_worst)
        self.job = Job(
            self.ctx.scheduler,
            self.state.owner,
            _optimise,
            self._done,
            self._failed,
            on_progress=self._on_progress,
            name="optimise",
        )

    # ------------------------------------------------------------ the task
    def _on_upload(self) -> None:
        uploaded = self.upload.value
        self.open_file(uploaded.name, uploaded.content)

    def open_file(self, name: str, content: bytes) -> bool:
        """Take the task in the bytes of a task file; False (and the field at fault) if it
        is refused.  Its search settings, if it has any, fill the search boxes."""
        try:
            task = read_task_file(bytes(content))
        except ValueError as exc:
            self.state.warn("Invalid task file", f"{name}: {exc}; the previous task is kept")
            return False
        with self.bind.quietly():
            self.population.value = task.population
            self.generations.value = task.generations
            self.seed.value = task.seed
        self._take(task, f"**{plain(name)}** ({plain(task.name)})", [])
        return True

    def build_task(self) -> bool:
        """Take the task of the builder's inputs; False (and the reason) if refused."""
        try:
            task, notes = self.builder.task()
        except ValueError as exc:
            self.state.warn("Task not built", f"{exc}; the previous task is kept")
            return False
        self._take(task, "**Built from this session**", notes)
        return True

    def _take(self, task: Task, origin: str, notes: list[str]) -> None:
        self.task = task
        self.summary.content = "  \n".join([origin, *describe_task(task), *notes])
        self.run_button.disabled = self.job.busy
        self.state.say(
            f"Design task: {len(task.poses):,} poses, objectives {', '.join(task.objectives)}"
        )

    # ------------------------------------------------------------ the search
    def start(self) -> bool:
        """Start optimising the task with the search boxes' settings; False (and why) if
        there is no task, a run is going on or a setting is refused."""
        if self.task is None:
            self.state.warn("No task", "open a task file or build one first")
            return False
        if self.job.busy:
            self.state.say("Optimisation: a run is going on already")
            return False
        try:
            task = self.task.with_search(
                *(_whole(h.value) for h in (self.population, self.generations, self.seed))
            )
        except ValueError as exc:
            self.state.warn("Optimisation not started", str(exc))
            return False
        self.run = Run(task)
        self.shown_fraction = 0.0
        self.run_button.disabled = True
        self.cancel_button.disabled = False
        self.progress.value = 0.0
        self.progress.animated = True
        self.progress.visible = True
        self.status.content = status_text(self.run)
        self.state.say(
            f"Optimisation started: population {task.population}, {task.generations} "
            f"generations, seed {task.seed}"
        )
        self.job.start(self.run, self.ctx.shared.engine)
        return True

    def cancel(self) -> None:
        """Stop the run: the search ends after the designs being evaluated and shows the
        last finished generation's front."""
        if self.run is not None and self.job.busy:
            self.run.stop.set()
            self.cancel_button.disabled = True
            self.status.content = status_text(self.run)

    def _on_progress(self, fraction: float) -> None:
        self.shown_fraction = fraction
        self.progress.value = 100.0 * fraction
        if self.run is not None:
            self.status.content = status_text(self.run)

    def _ended(self) -> None:
        self.progress.animated = False
        self.run_button.disabled = self.task is None
        self.cancel_button.disabled = True

    def _failed(self, args, exc: Exception) -> None:
        self._ended()
        self.progress.visible = False
        self.status.content = f"**Failed**: {plain(exc)}"
        self.state.warn("Optimisation failed", str(exc))

    def _done(self, args, result: OptimizationResult | None) -> None:
        self._ended()
        if result is None:
            self.progress.visible = False
            self.status.content = "Cancelled while waiting in line; nothing was evaluated."
            self.state.say("Optimisation cancelled before it started")
            return
        self.result = result
        self.status.content = outcome_text(result)
        self.state.say("Optimisation: " + outcome_text(result).replace("**", ""))
        self._show_result()

    # ------------------------------------------------------------ the front
    def _show_result(self) -> None:
        result = self.result
        objectives = list(result.task.objectives)
        several = len(objectives) > 2
        with self.bind.quietly():
            if len(objectives) > 1:
                self.x_axis.options, self.y_axis.options = objectives, objectives
                self.x_axis.value, self.y_axis.value = objectives[0], objectives[1]
            options = [design_option(i, f, objectives) for i, f in enumerate(result.front)]
            self.pick.options = options or ["no design meets the task"]
            self.pick.value = self.pick.options[0]
        self.x_axis.visible = self.y_axis.visible = several
        self.pick.disabled = not result.front
        self.apply_button.disabled = self.worst_button.disabled = not result.front
        self._draw()
        self._show_picked()

    def picked(self) -> int | None:
        """Index into the front of the design picked (None without a front)."""
        if self.result is None or not self.result.front:
            return None
        return list(self.pick.options).index(self.pick.value)

    def _on_pick(self) -> None:
        self._draw()
        self._show_picked()

    def _draw(self) -> None:
        result, i = self.result, self.picked()
        if result is None or i is None:
            self.chart.visible = False
            return
        objectives = result.task.objectives
        if len(objectives) == 1:
            name = objectives[0]
            evaluations, best = best_so_far(self.run, result)
            mark = np.full(len(best), np.nan)
            mark[-1] = best[-1]
            data, x_label, y_label = (
                (evaluations, best, mark),
                "designs evaluated",
                axis_label(name),
            )
            title = f"{y_label}: best so far"
        else:
            x, y = self.x_axis.value, self.y_axis.value
            data, x_label, y_label = front_chart(result, x, y, i), axis_label(x), axis_label(y)
            title = "Pareto front"
        self.chart.title = title
        self.chart.series = (
            {"label": x_label},
            points_series("front" if len(objectives) > 1 else "best so far", FRONT_COLOR, 6),
            points_series(f"design {i + 1}", PICKED_COLOR, 11),
        )
        self.chart.axes = ({"label": x_label}, {"label": y_label})
        self.chart.data = tuple(np.asarray(d, dtype=float) for d in data)
        self.chart.visible = True

    def _show_picked(self) -> None:
        i = self.picked()
        if i is None:
            self.picked_text.content = "" if self.result is None else "No design meets the task."
            return
        self.picked_text.content = picked_table(self.result, i)

    # ------------------------------------------------------------ on the mechanism
    def apply(self) -> None:
        """Apply the picked design to the construction and replay the task on it, ending
        at the design's worst pose."""
        i = self.picked()
        if i is None:
            return
        chosen = self._apply_design(i)
        self.state.play_task(TaskMotion(self.result.task, chosen.worst_pose))

    def show_worst(self) -> None:
        """Apply the picked design (if it is not the construction) and show its worst pose."""
        i = self.picked()
        if i is None:
            return
        task = self.result.task
        self.state.stop_task("worst pose shown")
        chosen = self._apply_design(i)
        self.state.set_pose(task.poses[chosen.worst_pose], source="task")
        self.state.say(f"Worst pose of design {i + 1}: {worst_text(chosen, task)}")

    def _apply_design(self, i: int):
        chosen = self.result.front[i]
        if chosen.design != self.state.design:
            self.state.set_design(chosen.design)
            self.state.say(f"Design {i + 1} of the front applied: {design_text(chosen)}")
        return chosen


def _whole(value):
    """A number box's value as an int when it is a whole number (the core refuses 40.0)."""
    return int(value) if isinstance(value, float) and value.is_integer() else value
