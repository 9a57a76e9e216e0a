"""What the app starts with unless told otherwise, and which hosts are this machine: light
on purpose, so that ``python -m app`` checks its options before it loads the server."""

from __future__ import annotations

from hybridpm.model.design import Design

#: The construction every new session starts with (the thesis's default design, mm).
DEFAULT_DESIGN = Design(1000.0, 1500.0, 2000.0)
#: Sessions one server holds at most unless told otherwise (each costs about 20 MB and a
#: share of two cores).
MAX_SESSIONS = 24
#: Hosts that are this machine.
LOOPBACK_HOSTS = frozenset({"127.0.0.1", "localhost", "::1", "[::1]"})
