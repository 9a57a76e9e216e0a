"""Extra panels of the app, each a function ``build(session)`` that adds its own tab.

They are built in this order between the File and Help tabs.
"""

from __future__ import annotations

from . import (
    panel_actuators,
    panel_dynamics,
    panel_replay,
    panel_singularity,
    panel_sweep,
    panel_synthesis,
    panel_workspace,
)

EXTRA_PANELS: list = [
    panel_dynamics.build,
    panel_synthesis.build,
    panel_singularity.build,
    panel_actuators.build,
    panel_sweep.build,
    panel_replay.build,
    panel_workspace.build,
]
