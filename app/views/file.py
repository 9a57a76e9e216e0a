"""The Record tab: sampling poses into a recording and saving it as an ``.ikd`` file."""

from __future__ import annotations

import viser

from ..binding import SETTLE
from .base import View


class FileView(View):
    """``Sample data`` records every pose change; ``Samples``, ``Clear data``, ``File name``
    (``.ikd`` added) and ``Save`` (a browser download)."""

    title = "Record"
    icon = viser.Icon.FILE

    def build(self) -> None:
        gui, state = self.gui, self.state
        self.sample_toggle = gui.add_checkbox(
            "Sample data", False, hint="record every change of the platform pose"
        )
        self.bind.on_change(self.sample_toggle, self._on_sample_toggle)
        self.sample_count = gui.add_number("Samples", 0, step=1, disabled=True)
        self.clear_button = gui.add_button("Clear data", icon=viser.Icon.TRASH)
        self.bind.on_click(self.clear_button, state.clear_recording)
        self.file_name = gui.add_text("File name", state.file_name)
        self.bind.on_change(
            self.file_name, self._on_file_name, settle=SETTLE, valid=state.file_name_for
        )
        self.save_button = gui.add_button("Save", icon=viser.Icon.DOWNLOAD)
        self.bind.on_click(self.save_button, self.save)
        self.on("recording", lambda _: self.show())
        self.on("file", lambda _: self.bind.write(self.file_name, self.state.file_name))

    def _on_sample_toggle(self) -> None:
        if self.sample_toggle.value:
            self.attempt("Recording full", self.state.start_sampling, self.show, kept="")
        else:
            self.state.stop_sampling()

    def _on_file_name(self) -> None:
        self.attempt(
            "Invalid file name",
            lambda: self.state.set_file_name(self.file_name.value),
            lambda: self.bind.write(self.file_name, self.state.file_name),
            kept="",
        )

    def show(self) -> None:
        with self.bind.quietly():
            self.sample_toggle.value = self.state.sampling
            self.sample_count.value = len(self.state.recording)

    def save(self) -> None:
        """Download the recording as an ``.ikd`` file in the browser."""
        state = self.state
        data, n, name = state.ikd_bytes(), len(state.recording), state.file_name
        self.ctx.surface.download(name, data)
        state.say(f"Data saved to: {name} ({n} samples)")
