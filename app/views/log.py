"""The Command line: the log of executed commands, newest last, below the modes."""

from __future__ import annotations

from ..text import code_block
from .base import View

#: Log lines shown.
LINES_SHOWN = 12


class LogView(View):
    """The last :data:`LINES_SHOWN` lines of the session's log."""

    def build(self) -> None:
        with self.gui.add_folder("Command line"):
            self.text = self.gui.add_markdown("")
        self.on("log", lambda _: self.show())
        self.show()

    def show(self) -> None:
        self.text.content = code_block(list(self.state.log)[-LINES_SHOWN:])
