"""The hidden box through which the page script (``app/client.js``) talks to the session:
keyboard shortcuts and the page's address (see :mod:`app.state.shortcuts`)."""

from __future__ import annotations

from .base import View

#: The label the page script finds the box by (and hides its row).
CHANNEL_LABEL = "hybridpm-channel"


class ChannelView(View):
    """One text box, hidden by the page script, outside every tab so it always exists."""

    def build(self) -> None:
        self.box = self.gui.add_text(CHANNEL_LABEL, "")
        self.bind.on_change(self.box, self._receive)

    def _receive(self) -> None:
        try:
            self.state.keys.receive(str(self.box.value))
        except ValueError:
            pass  # not the page script's: nothing a user did, nothing to tell
