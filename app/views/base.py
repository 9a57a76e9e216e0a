"""What every view has: the session's state, its surface and the binder."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..binding import Binder
from ..jobs import Scheduler
from ..shared import Shared
from ..state.session import Change, SessionState
from ..surface import Surface


@dataclass
class Context:
    """The parts of a session a view is built with, and what the server's sessions share."""

    state: SessionState
    surface: Surface
    binder: Binder
    scheduler: Scheduler
    shared: Shared


class View:
    """A part of the GUI or the scene that shows the session state.

    A view builds its handles in :meth:`build` (inside the tab or folder it is given),
    subscribes to the state changes it shows and writes only its own handles.  It changes
    the session only through the state's methods.  ``title`` and ``icon`` name the sub-tab
    of a view that lives in one (see :mod:`app.layout`).
    """

    title = ""
    icon = None

    def __init__(self, ctx: Context):
        self.ctx = ctx
        self.state = ctx.state
        self.bind = ctx.binder
        self.gui = ctx.surface.gui
        self.scene = ctx.surface.scene
        self.build()

    def build(self) -> None:
        """Add the view's handles and subscriptions."""

    def on(self, kind: str, fn: Callable[[Change], None]) -> None:
        """Run ``fn(change)`` on every state change of ``kind``."""
        self.state.subscribe(kind, fn)

    def attempt(
        self,
        title: str,
        action: Callable[[], object],
        revert: Callable[[], None] | None = None,
        kept: str = "the previous value is kept",
    ) -> bool:
        """Run ``action()``; on a ValueError warn with its message and ``kept`` (the last
        good state stays) and ``revert()`` the handles.  True when the action went through."""
        try:
            action()
        except ValueError as exc:
            self.state.warn(title, f"{exc}; {kept}" if kept else str(exc))
            if revert is not None:
                revert()
            return False
        return True
