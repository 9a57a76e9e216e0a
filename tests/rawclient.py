"""A raw websocket client of the app, as a script or an attacker would write one: it
speaks viser's wire format (msgpack dictionaries) without a browser."""

from __future__ import annotations

import msgspec
import viser
from websockets.sync.client import connect

CAMERA = {
    "type": "ViewerCameraMessage",
    "wxyz": [1.0, 0.0, 0.0, 0.0],
    "position": [3000.0, -3000.0, 3000.0],
    "fov": 1.0,
    "near": 1.0,
    "far": 1e6,
    "image_height": 600,
    "image_width": 800,
    "look_at": [0.0, 0.0, 1000.0],
    "up_direction": [0.0, 0.0, 1.0],
}


def open_client(port: int, *, origin: str | None = "same", headers: dict | None = None, path: str = "/"):
    """A connected websocket; the server counts it as a client once it has sent its camera.

    ``origin="same"`` sends the page's own origin; None sends no Origin header.
    """
    if origin == "same":
        origin = f"http://127.0.0.1:{port}"
    ws = connect(
        f"ws://127.0.0.1:{port}{path}",
        origin=origin,
        additional_headers=headers or {},
        subprotocols=["viser-v" + viser.__version__],
        open_timeout=10,
        max_size=None,
    )
    send(ws, CAMERA)
    return ws


def send(ws, message: dict) -> None:
    ws.send(msgspec.msgpack.encode(message))


def set_value(ws, uuid: str, value) -> None:
    """What a browser sends when an input's value changes."""
    send(ws, {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})
