"""Extra panels of the app, each a function ``build(session)`` that adds its own tab.

They are built in this order between the File and Help tabs.
"""

from __future__ import annotations

from . import panel_dynamics, panel_synthesis

EXTRA_PANELS: list = [panel_dynamics.build, panel_synthesis.build]
