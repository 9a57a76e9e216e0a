"""``hybridpm serve``: start the browser app.

The app is the layer above the core: the core does not import it, and this command loads
it by name only when it runs.  Its options are the app's own (``python -m app --help``),
passed on unchanged.
"""

from __future__ import annotations

import importlib


def register(sub) -> None:
    """Add the ``serve`` sub-command."""
    serve = sub.add_parser(
        "serve",
        help="start the browser app (options as python -m app: --host, --port, --token, ...)",
        add_help=False,
        # Nothing here is an option of this parser: every word goes to the app's own.
        prefix_chars="\0",
    )
    serve.add_argument("options", nargs="*")
    serve.set_defaults(run=_run_serve)


def _run_serve(args) -> int:
    app_main = importlib.import_module("app.main")
    return app_main.main(args.options, prog="hybridpm serve")
