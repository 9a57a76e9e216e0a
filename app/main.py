"""Command-line start of the browser application: ``python -m app`` or ``hybridpm serve``.

A server that cannot start says why in one line on stderr and exits with code 2, at once:
a port outside 0..65535, a host that does not resolve or is not an address of this
machine, a port already taken (never another port in its place, as viser would pick), or a
server that is not listening within ``START_TIMEOUT`` seconds.  Ctrl-C and SIGTERM close
every session and exit with code 0.
"""

from __future__ import annotations

import argparse
import errno
import signal
import socket
import sys
import threading

#: Seconds the server may take to listen once the address is known to be free.
START_TIMEOUT = 30.0


class StartError(Exception):
    """The server cannot start: the one-line reason."""


def check_address(host: str, port: int) -> None:
    """Raise :class:`StartError` unless ``host``:``port`` can be listened on now.

    The sockets are bound as the server binds them (every address the host resolves to,
    ``SO_REUSEADDR`` as asyncio sets it) and closed again.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise StartError(f"port must be in 0..65535, got {port!r}")
    try:
        infos = socket.getaddrinfo(
            host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE
        )
    except (OSError, UnicodeError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise StartError(f"cannot resolve the host {host!r}: {reason}") from None
    for family, kind, proto, _, address in infos:
        try:
            sock = socket.socket(family, kind, proto)
        except OSError:
            continue  # a family this machine lacks (asyncio skips it too)
        with sock:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6:
                sock.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            try:
                sock.bind(address)
            except OSError as exc:
                raise StartError(f"cannot listen on {host}:{port}: {_reason(exc)}") from None


def _reason(exc: OSError) -> str:
    if exc.errno == errno.EADDRINUSE:
        return "the port is already in use"
    if exc.errno == errno.EADDRNOTAVAIL:
        return "the host is not an address of this machine"
    if exc.errno == errno.EACCES:
        return "permission denied (ports below 1024 need privileges)"
    return exc.strerror or str(exc)


def start(host: str, port: int):
    """A running :class:`app.server.HybridApp` on exactly ``host``:``port``.

    Raises
    ------
    StartError
        When the address is refused, or the server is not listening on it within
        ``START_TIMEOUT`` seconds (viser starts its server in a thread and would wait for
        it forever, or move to the next port).
    """
    check_address(host, port)
    from .server import HybridApp  # viser: heavy, and not needed for a refused address

    made: dict = {}

    def make() -> None:
        try:
            made["app"] = HybridApp(host=host, port=port)
        except Exception as exc:  # reported by the caller as one line
            made["error"] = exc

    # viser's own wait for its server thread has no timeout: wait in a thread of ours.
    maker = threading.Thread(target=make, name="hybridpm-start", daemon=True)
    maker.start()
    maker.join(START_TIMEOUT)
    if maker.is_alive():
        raise StartError(
            f"the server did not start listening on {host}:{port} within {START_TIMEOUT:g} s"
        )
    if "error" in made:
        raise StartError(f"cannot serve on {host}:{port}: {made['error']}")
    app = made["app"]
    if port and app.port != port:
        # Taken between the check and viser's bind: viser moved to another port.
        app.stop()
        raise StartError(f"cannot listen on {host}:{port}: the port is already in use")
    return app


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt  # SIGTERM stops the server as Ctrl-C does


def serve(host: str = "127.0.0.1", port: int = 8080) -> int:
    """Run the app until Ctrl-C or SIGTERM; returns the exit code (2 when it cannot start)."""
    try:
        app = start(host, port)
    except StartError as exc:
        print(f"hybridpm: error: {exc}", file=sys.stderr)
        return 2
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    print(f"hybridpm is running at {app.url}  (Ctrl-C to stop)", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        print("\nstopping", flush=True)
    finally:
        app.stop()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m app",
        description="hybridpm browser app",
        epilog="example: python -m app --port 8081",
    )
    parser.add_argument(
        "--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)"
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="port, 0..65535 (default 8080; 0 picks a free one)"
    )
    args = parser.parse_args(argv)
    return serve(args.host, args.port)
