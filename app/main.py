"""Command-line start of the browser application: ``python -m app`` or ``hybridpm serve``."""

from __future__ import annotations

import argparse
import sys
import threading


def serve(host: str = "127.0.0.1", port: int = 8080) -> int:
    """Run the app until Ctrl-C; returns the exit code."""
    from .server import HybridApp

    try:
        app = HybridApp(host=host, port=port)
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m app", description="hybridpm browser app")
    parser.add_argument(
        "--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)"
    )
    parser.add_argument(
        "--port", type=int, default=8080, help="port (default 8080; 0 picks a free one)"
    )
    args = parser.parse_args(argv)
    if not 0 <= args.port <= 65535:
        parser.error(f"port must be in 0..65535, got {args.port}")
    return serve(args.host, args.port)
