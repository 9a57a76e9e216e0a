"""Command-line start of the browser application."""

from __future__ import annotations

import argparse


def serve(host: str = "127.0.0.1", port: int = 8080) -> int:
    """Start the viser server (filled by the app issue)."""
    print(f"hybridpm app: not built yet (would serve on http://{host}:{port})")
    return 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m app", description="hybridpm browser app")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    args = parser.parse_args(argv)
    return serve(args.host, args.port)
