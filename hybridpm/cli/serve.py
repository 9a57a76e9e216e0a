"""``hybridpm serve``: start the browser app.

The app is the layer above the core: the core does not import it, and this command loads
it by name only when it runs (declared as the one allowed crossing in the import-linter
contracts of ``pyproject.toml``).
"""

from __future__ import annotations

import importlib


def register(sub) -> None:
    """Add the ``serve`` sub-command."""
    serve = sub.add_parser("serve", help="start the browser app")
    serve.add_argument("--host", default="127.0.0.1")
    serve.add_argument("--port", type=int, default=8080)
    serve.set_defaults(run=_run_serve)


def _run_serve(args) -> int:
    app_main = importlib.import_module("app.main")
    return app_main.serve(host=args.host, port=args.port)
