"""``hybridpm serve``: start the browser app.

The app is the layer above the core: the core does not import it, and this command loads
it by name only when it runs (declared as the one allowed crossing in the import-linter
contracts of ``pyproject.toml``).
"""

from __future__ import annotations

import argparse
import importlib

_EPILOG = """\
The URL is printed at start; Ctrl-C or SIGTERM closes every session and stops the server
(exit code 0).  A port that is out of range or taken, or a host that does not resolve or
is not an address of this machine, is an error with exit code 2.

examples:
  hybridpm serve
  hybridpm serve --host 0.0.0.0 --port 8081"""


def register(sub) -> None:
    """Add the ``serve`` sub-command."""
    serve = sub.add_parser(
        "serve",
        help="start the browser app",
        description="Start the browser app (the same as python -m app).",
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    serve.add_argument(
        "--host", default="127.0.0.1", help="interface to listen on (default 127.0.0.1)"
    )
    serve.add_argument(
        "--port", type=int, default=8080, help="port, 0..65535 (default 8080; 0 picks a free one)"
    )
    serve.set_defaults(run=_run_serve)


def _run_serve(args) -> int:
    app_main = importlib.import_module("app.main")
    return app_main.serve(host=args.host, port=args.port)
