"""One browser tab: its headless state, the surface it is shown on and its views."""

from __future__ import annotations

from hybridpm.model.design import Design

from . import layout, viser_hooks
from .binding import Binder
from .defaults import DEFAULT_DESIGN
from .jobs import Scheduler
from .shared import Shared
from .state.session import SessionState
from .surface import Surface
from .views.base import Context, View


class Session:
    """A session: :attr:`state` computes, the views of :mod:`app.layout` show it.

    Parameters
    ----------
    surface : Surface
        Where the views draw (a browser tab's GUI and scene).
    scheduler : Scheduler
        The server's timer thread.
    design : Design
        The construction to start with.
    seed : int, optional
        Seed of the demonstration's random motions.
    shared : Shared, optional
        What the server's sessions share (its optimisation engine); by default the
        session has its own, freed when it closes.
    """

    def __init__(
        self,
        surface: Surface,
        scheduler: Scheduler,
        design: Design = DEFAULT_DESIGN,
        seed: int | None = None,
        shared: Shared | None = None,
        pose=None,
    ):
        self.surface = surface
        self._own = shared is None
        self.shared = Shared() if shared is None else shared
        self.state = SessionState(design, scheduler, seed=seed, batch=surface.batch)
        self.binder = Binder(self.state.owner, scheduler, viser_hooks.send_value)
        self.state.subscribe("notice", lambda change: surface.notify(*change.detail))
        with self.state.changing():
            self.views = layout.build(
                Context(self.state, surface, self.binder, scheduler, self.shared)
            )
        if pose is None:
            self.state.say("Ready: platform at the reset position")
        else:
            with self.state.changing():
                self.state.set_pose(pose, source="user")
            self.state.say("Ready: platform at the pose asked at start")

    def view(self, cls: type[View]) -> View:
        """The session's view of class ``cls``."""
        return self.views[cls]

    @property
    def closed(self) -> bool:
        return self.state.closed

    def close(self) -> None:
        """Free the session: its players, timed calls and background jobs stop."""
        self.state.close()
        if self._own:
            self.shared.close()
