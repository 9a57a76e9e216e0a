"""The Help tab: a short guide to the controls and conventions."""

from __future__ import annotations

import viser

from .base import View
from .help_text import GUIDE


class HelpView(View):
    """The guide (:data:`~app.views.help_text.GUIDE`)."""

    title = "Guide"
    icon = viser.Icon.HELP

    def build(self) -> None:
        self.gui.add_markdown(GUIDE)
