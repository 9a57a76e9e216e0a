"""Command-line start of the browser application: ``python -m app`` or ``hybridpm serve``."""

from __future__ import annotations

import argparse
import secrets
import sys
import threading

from .server import MAX_SESSIONS, HybridApp
from .viser_hooks import LOOPBACK_HOSTS


def serve(
    host: str = "127.0.0.1",
    port: int = 8080,
    *,
    token: str | None = None,
    allowed_origins=(),
    max_sessions: int = MAX_SESSIONS,
) -> int:
    """Run the app until Ctrl-C; returns the exit code."""
    try:
        app = HybridApp(
            host=host,
            port=port,
            token=token,
            allowed_origins=allowed_origins,
            max_sessions=max_sessions,
        )
    except OSError as exc:
        print(f"hybridpm: cannot serve on {host}:{port}: {exc}", file=sys.stderr)
        return 2
    print(f"hybridpm is running at {app.url}  (Ctrl-C to stop)", flush=True)
    try:
        threading.Event().wait()
    except KeyboardInterrupt:
        print("\nstopping", flush=True)
    finally:
        app.stop()
    return 0


def add_serve_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m app`` and ``hybridpm serve``."""
    parser.add_argument(
        "--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)"
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="port (default 8080; 0 picks a free one)"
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


def run(args: argparse.Namespace, error) -> int:
    """Serve with parsed options; ``error(message)`` reports a usage error."""
    if not 0 <= args.port <= 65535:
        return error(f"port must be in 0..65535, got {args.port}")
    if args.max_sessions < 1:
        return error(f"--max-sessions must be at least 1, got {args.max_sessions}")
    token = args.token
    if token == "":
        token = secrets.token_urlsafe(24)
    if token is None and args.host not in LOOPBACK_HOSTS and not args.insecure:
        return error(
            f"refusing to listen on {args.host} without a token: pass --token (or --insecure "
            "to serve anyone who can reach it)"
        )
    return serve(
        args.host,
        args.port,
        token=token,
        allowed_origins=args.allow_origin,
        max_sessions=args.max_sessions,
    )


def main(argv: list[str] | None = None, prog: str = "python -m app") -> int:
    """Parse the options and serve; returns the exit code."""
    parser = argparse.ArgumentParser(prog=prog, description="hybridpm browser app")
    add_serve_arguments(parser)
    args = parser.parse_args(argv)
    return run(args, parser.error)
