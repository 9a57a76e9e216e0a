"""A view whose *Run* starts a cancellable background job (the Simulate and Tolerances tabs)."""

from __future__ import annotations

import viser

from ..jobs import Job
from ..text import plain
from .base import View


class RunView(View):
    """*Run*, *Cancel*, a progress bar and a status line over one :class:`~app.jobs.Job`.

    A subclass builds its inputs and calls :meth:`add_run_controls` where the controls go;
    it gives :meth:`make_request` (the run of its inputs, with a ``label``; ValueError
    names a bad input) and ``_done(args, result)`` (which calls :meth:`_idle`), and may
    change :meth:`running_text` and :meth:`_on_progress`.  ``what`` names the run in the log
    ("Simulation"), ``refusal`` is the status word of a refused one ("Not simulated"),
    ``run_label`` and ``run_icon`` name the *Run* button.

    Attributes
    ----------
    request : object or None
        The inputs of the last run started.
    """

    what = "Run"
    refusal = "Not run"
    run_label = "Run"
    run_icon = viser.Icon.PLAYER_PLAY

    def add_run_controls(self, compute, name: str) -> None:
        """Add ``run_button``, ``cancel_button``, ``progress``, ``status`` and the ``job``
        running ``compute(request, progress=...)``."""
        gui = self.gui
        self.request = None
        self.run_button = gui.add_button(self.run_label, icon=self.run_icon)
        self.bind.on_click(self.run_button, self.run)
        self.cancel_button = gui.add_button("Cancel", icon=viser.Icon.PLAYER_STOP, disabled=True)
        self.bind.on_click(self.cancel_button, self.cancel)
        self.progress = gui.add_progress_bar(0.0, animated=True, visible=False)
        self.status = gui.add_markdown("")
        self.job = Job(
            self.ctx.scheduler,
            self.state.owner,
            compute,
            self._done,
            self._failed,
            on_progress=self._on_progress,
            name=name,
        )

    def make_request(self):
        """The run the inputs describe; ValueError names the bad input."""
        raise NotImplementedError

    def running_text(self, request) -> str:
        """The status line of a run that has started."""
        return f"**Running** {plain(request.label)} ..."

    def run(self) -> bool:
        """Start the run of the inputs in the background (a run still going is cancelled);
        False (and a message) when the inputs are refused."""
        try:
            request = self.make_request()
        except ValueError as exc:
            self._reject(str(exc))
            return False
        self.request = request
        self.progress.value = 0.0
        self.progress.visible = True
        self.cancel_button.disabled = False
        self.status.content = self.running_text(request)
        self.state.say(f"{self.what} of {request.label} started")
        self.job.start(request)
        return True

    def cancel(self) -> None:
        """Stop the run (its result is dropped; the previous one stays)."""
        if not self.job.busy:
            return
        self.job.cancel()
        self._idle()
        self.status.content = "**Cancelled**. The previous results are kept."
        self.state.say(f"{self.what} of {self.request.label} cancelled")

    def _idle(self) -> None:
        self.progress.visible = False
        self.cancel_button.disabled = True

    def _on_progress(self, fraction: float) -> None:
        if self.job.busy:
            self.progress.value = 100.0 * fraction

    def _reject(self, why: str) -> None:
        self.status.content = f"**{self.refusal}**: {plain(why)}. The previous results are kept."
        self.state.warn(f"{self.what} not run", why)

    def _failed(self, args, exc: Exception) -> None:
        self._idle()
        why = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        self._reject(why)

    def _done(self, args, result) -> None:
        raise NotImplementedError
