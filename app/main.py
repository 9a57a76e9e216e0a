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
import secrets
import signal
import socket
import sys
import threading
from pathlib import Path

import numpy as np

from hybridpm.io.designfile import read_design
from hybridpm.model.design import Design
from hybridpm.model.units import pose_from_display, pose_to_display

from .defaults import DEFAULT_DESIGN, LOOPBACK_HOSTS, MAX_SESSIONS
from .state.pose import pose_ranges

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


def start(host: str, port: int, **options):
    """A running :class:`app.server.HybridApp` on exactly ``host``:``port``; ``options`` are
    the app's other arguments.

    Raises
    ------
    StartError
        When the address is refused, or the server is not listening on it within
        ``START_TIMEOUT`` seconds (viser starts its server in a thread and would wait for
        it forever, or move to the next port).
    """
    check_address(host, port)
    # Loaded only now: a refused start is told at once, not after the seconds this takes.
    from .server import HybridApp

    made: dict = {}

    def make() -> None:
        try:
            made["app"] = HybridApp(host=host, port=port, **options)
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


def serve(host: str = "127.0.0.1", port: int = 8080, **options) -> int:
    """Run the app until Ctrl-C or SIGTERM; returns the exit code (2 when it cannot start).
    ``options`` are :class:`~app.server.HybridApp`'s (token, design, pose, ...)."""
    try:
        app = start(host, port, **options)
    except StartError as exc:
        print(f"hybridpm: error: {exc}", file=sys.stderr)
        return 2
    # Inside the try from the first word printed: a signal sent as soon as the address is
    # read must still stop the server (else its threads would keep the process alive).
    try:
        if threading.current_thread() is threading.main_thread():
            # Ctrl-C stops a server even when its parent started it with SIGINT ignored or
            # blocked (as a test runner or a script may, and a child inherits both).
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
            signal.signal(signal.SIGINT, signal.default_int_handler)
            signal.signal(signal.SIGTERM, _terminate)
        print(f"hybridpm is running at {app.url}  (Ctrl-C to stop)", flush=True)
        threading.Event().wait()
    except KeyboardInterrupt:
        print("\nstopping", flush=True)
    finally:
        app.stop()
    return 0


EPILOG = """\
The URL is printed at start; Ctrl-C or SIGTERM closes every session and stops the server
(exit code 0).  A port that is out of range or taken, or a host that does not resolve or
is not an address of this machine, is an error with exit code 2.

examples:
  {prog}
  {prog} --port 8081 --design my_design.json --pose 0 0 1500 0 10 0
  {prog} --host 0.0.0.0 --token"""


def add_serve_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m app`` and ``hybridpm serve``."""
    parser.add_argument(
        "--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)"
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="port, 0..65535 (default 8080; 0 picks a free one)"
    )
    parser.add_argument(
        "--design",
        type=Path,
        metavar="FILE.json",
        help="start every tab on this design file (as written by Construction > Save design)",
    )
    parser.add_argument(
        "--pose",
        nargs=6,
        type=float,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="start every tab at this pose (mm and degrees; default the reset pose)",
    )
    parser.add_argument(
        "--token",
        nargs="?",
        const="",
        default=None,
        metavar="SECRET",
        help="require this secret (a random one when none is given) on the page and the "
        "websocket; the address printed at start carries it",
    )
    parser.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="also accept websocket connections from pages of ORIGIN (scheme://host:port)",
    )
    parser.add_argument(
        "--insecure",
        action="store_true",
        help="listen on a non-loopback interface without a token (anyone who can reach it "
        "gets a session)",
    )
    parser.add_argument(
        "--max-sessions",
        type=int,
        default=MAX_SESSIONS,
        metavar="N",
        help=f"browser tabs served at once (default {MAX_SESSIONS})",
    )


def start_state(design_file: Path | None, pose_display) -> tuple[Design | None, np.ndarray | None]:
    """The design of ``design_file`` and the pose (6,) (design unit, radians) of
    ``pose_display`` (mm and degrees), each None when not given; ValueError names what is
    wrong (a pose outside the design's pose ranges, an unreadable file)."""
    design = None
    if design_file is not None:
        design = read_design(design_file)  # its ValueError starts with the path
    if pose_display is None:
        return design, None
    pose = pose_from_display(np.asarray(pose_display, dtype=float))
    ranges = pose_ranges(design if design is not None else DEFAULT_DESIGN)
    if not np.all(np.isfinite(pose)):
        raise ValueError("--pose takes six finite numbers")
    outside = (pose < ranges[:, 0]) | (pose > ranges[:, 1])
    if outside.any():
        names = ("x", "y", "z", "roll", "pitch", "yaw")
        k = int(np.argmax(outside))
        low, high = pose_to_display(ranges.T)[:, k]
        raise ValueError(f"--pose {names[k]} must lie in [{low:g}, {high:g}] for this design")
    return design, pose


def run(args: argparse.Namespace, error) -> int:
    """Serve with parsed options; ``error(message)`` reports a usage error."""
    if args.max_sessions < 1:
        return error(f"--max-sessions must be at least 1, got {args.max_sessions}")
    try:
        design, pose = start_state(args.design, args.pose)
    except ValueError as exc:
        return error(str(exc))
    token = args.token
    if token == "":
        token = secrets.token_urlsafe(24)
    if token is None and args.host not in LOOPBACK_HOSTS and not args.insecure:
        return error(
            f"refusing to listen on {args.host} without a token: pass --token (or --insecure "
            "to serve anyone who can reach it)"
        )
    options = {} if design is None else {"design": design}
    return serve(
        args.host,
        args.port,
        token=token,
        allowed_origins=args.allow_origin,
        max_sessions=args.max_sessions,
        pose=pose,
        **options,
    )


def main(argv: list[str] | None = None, prog: str = "python -m app") -> int:
    """Parse the options and serve; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog=prog,
        description="Start the hybridpm browser app (also: hybridpm serve).",
        epilog=EPILOG.format(prog=prog),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_serve_arguments(parser)
    args = parser.parse_args(argv)
    return run(args, parser.error)
