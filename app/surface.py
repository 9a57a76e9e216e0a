"""Where the views of one session draw: its GUI, its scene and its client's services."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass

#: Seconds a render waits for the browser's frame (a hidden or stalled tab sends none).
RENDER_TIMEOUT = 30.0


@dataclass
class Surface:
    """The GUI and scene of one session, and what a client offers around them.

    Parameters
    ----------
    gui, scene : viser GuiApi, SceneApi
    atomic : callable
        Returns viser's atomic-update context (the browser applies what is sent inside
        together).
    notify : callable(title, text, color)
        Shows a notification.
    download : callable(name, data)
        Makes the browser save ``data`` (bytes) as ``name``.
    camera : object or None
        The client's camera, None when there is no client (tests).
    render : callable(width, height) -> array, or None
        The 3D view seen from the client's camera, rendered by the browser at ``width`` x
        ``height`` px: (height, width, 4) uint8 RGBA, transparent where nothing is drawn.
        It waits for the browser (call it off the session lock) and raises RuntimeError
        for a tab that closed, TimeoutError after :data:`RENDER_TIMEOUT` s.  None when
        there is no client (tests stub it).
    """

    gui: object
    scene: object
    atomic: Callable[[], contextlib.AbstractContextManager]
    notify: Callable[[str, str, str], None]
    download: Callable[[str, bytes], None]
    camera: object | None = None
    render: Callable[[int, int], object] | None = None

    @classmethod
    def of_client(cls, client) -> Surface:
        """The surface of a viser client (one browser tab)."""
        return cls(
            gui=client.gui,
            scene=client.scene,
            atomic=client.atomic,
            notify=lambda title, text, color: client.add_notification(
                title, text, color=color, auto_close_seconds=8.0
            ),
            download=lambda name, data: client.send_file_download(
                name, data, save_immediately=True
            ),
            camera=client.camera,
            render=lambda width, height: client.get_render(
                height, width, transport_format="png", timeout=RENDER_TIMEOUT
            ),
        )

    @contextlib.contextmanager
    def batch(self):
        """viser's atomic update, ended even when the body raises (viser's own context
        manager would leave the updates held back)."""
        context = self.atomic()
        context.__enter__()
        try:
            yield
        finally:
            context.__exit__(None, None, None)
