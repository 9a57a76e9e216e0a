"""Share what you see: the state code of the construction, pose and tool frame, and the "Copy link"
button whose link reopens them in the open mode and tab (the page script builds the link,
see ``app/client.js``; opening one is :meth:`app.state.shortcuts.Shortcuts.open`)."""

from __future__ import annotations

from hybridpm.io.statecode import encode_state

from .base import View

#: The labels the page script finds the code box and the button by.
CODE_LABEL = "Share code"
COPY_LABEL = "Copy link"


class ShareView(View):
    """Below the modes, so the link names the mode and tab the user is looking at."""

    def build(self) -> None:
        with self.gui.add_folder("Share"):
            self.code = self.gui.add_text(
                CODE_LABEL,
                "",
                disabled=True,
                hint="This construction and pose; a link with ?state=CODE opens them",
            )
            self.copy = self.gui.add_button(
                COPY_LABEL,
                hint="Copy a link that opens this construction, pose, mode and tab in a new tab",
            )
        self.bind.on_click(self.copy, lambda: self.state.say("Share link copied"))
        self.on("settled", lambda _: self.show())
        self.on("design", lambda _: self.show())
        self.on("tool", lambda _: self.show())
        self.show()

    def show(self) -> None:
        self.bind.write(self.code, encode_state(self.state.design, self.state.pose, self.state.tool))
