"""A raw websocket client of the app, as a script or an attacker would write one: it
speaks viser's wire format (msgpack dictionaries) without a browser."""

from __future__ import annotations

import threading

import msgspec
import viser
import zstandard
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


def receive(ws, timeout: float | None = None) -> list[dict]:
    """The messages of the next window the server sends (viser's framing: two sizes, the
    zstd-compressed msgpack, raw binary buffers left as placeholders); TimeoutError if none
    comes within ``timeout`` s."""
    raw = ws.recv(timeout=timeout)
    size, compressed = int.from_bytes(raw[:8], "little"), int.from_bytes(raw[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(raw[16 : 16 + compressed], max_output_size=size)
    return list(msgspec.msgpack.decode(inner)["messages"])


class AppClient:
    """A raw client of one app session that follows its GUI: the uuid and the latest value
    of every input by (kind, label), kind being "Slider", "Text", "Checkbox", ...

    A thread reads the websocket all along (as a browser does), so the server never waits
    on this client.
    """

    def __init__(self, port: int):
        self.ws = open_client(port)
        self.uuids: dict[tuple[str, str], str] = {}
        self.values: dict[str, object] = {}
        self.windows = 0
        self._changed = threading.Condition()
        self._closed = False
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        while not self._closed:
            try:
                messages = receive(self.ws, timeout=0.5)
            except TimeoutError:
                continue
            except Exception:  # closed
                return
            with self._changed:
                self.windows += 1
                for m in messages:
                    kind = m.get("type", "")
                    if kind == "GuiUpdateMessage" and "value" in m["updates"]:
                        self.values[m["uuid"]] = m["updates"]["value"]
                    elif kind.startswith("Gui") and "label" in m.get("props", {}):
                        key = (kind[3:].removesuffix("Message"), m["props"]["label"])
                        self.uuids.setdefault(key, m["uuid"])
                        if "value" in m:
                            self.values[m["uuid"]] = m["value"]
                self._changed.notify_all()

    def wait(self, predicate, timeout: float = 30.0) -> bool:
        """Wait until ``predicate(self)`` holds; False after ``timeout`` s."""
        with self._changed:
            return self._changed.wait_for(lambda: predicate(self), timeout)

    def value(self, kind: str, label: str):
        return self.values.get(self.uuids.get((kind, label)))

    def set(self, kind: str, label: str, value) -> None:
        set_value(self.ws, self.uuids[(kind, label)], value)

    def close(self) -> None:
        self._closed = True
        self.ws.close()
        self._reader.join(timeout=5)
