"""The live actuator efforts above the modes: what holds the platform at the current pose
under the Dynamics tab's load and, while the demonstration moves it, what the motion needs."""

from __future__ import annotations

from collections import deque

import numpy as np

from hybridpm.dynamics import inverse_dynamics
from hybridpm.dynamics.massprops import MassProperties
from hybridpm.dynamics.statics import holding_efforts
from hybridpm.kinematics.trajectory import Trajectory
from hybridpm.model.design import Design
from hybridpm.model.legs import ACTUATOR_NAMES

from ..state.motions import DEMO_RATE
from .base import View


def moving_efforts(design: Design, massprops: MassProperties, poses, rate: float) -> np.ndarray:
    """Efforts (6,) of the motion through the last three of ``poses`` (K >= 3, 6).

    The pose rates and accelerations at the last pose are second-order backward
    differences at ``rate`` Hz (the derivatives at the end of the parabola through them).
    """
    p = np.array(poses, dtype=float).reshape(-1, 6)[-3:]
    if len(p) < 3:
        raise ValueError("the moving efforts need three poses")
    p[:, 3:] = np.unwrap(p[:, 3:], axis=0)
    velocity = (3 * p[2] - 4 * p[1] + p[0]) * rate / 2
    acceleration = (p[2] - 2 * p[1] + p[0]) * rate**2
    one = Trajectory(np.zeros(1), p[2:], velocity[None], acceleration[None])
    return inverse_dynamics(design, massprops, one).efforts[0]


def effort_text(k: int, value: float) -> str:
    """An effort as shown: torques with 2 decimals (N m), forces with 1 (N)."""
    digits = 2 if k < 3 else 1
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def efforts_table(holding: np.ndarray, moving: np.ndarray | None) -> str:
    """Markdown table of the holding (and moving) efforts of the six actuators."""
    header = "| | holding |" + (" moving |" if moving is not None else "")
    rule = "|---|---:|" + ("---:|" if moving is not None else "")
    rows = []
    for k, name in enumerate(ACTUATOR_NAMES):
        unit = "N m" if k < 3 else "N"
        cells = [effort_text(k, holding[k])]
        if moving is not None:
            cells.append(effort_text(k, moving[k]))
        rows.append(f"| {name} ({unit}) | " + " | ".join(cells) + " |")
    return "\n".join([header, rule, *rows])


class EffortsView(View):
    """``Actuator efforts``: updated on every settled pose and load change.

    Attributes
    ----------
    holding, moving : arrays (6,) or None
        The efforts shown (None where not defined: a singular pose, no motion).
    """

    def build(self) -> None:
        with self.gui.add_folder("Actuator efforts", expand_by_default=False):
            self.table = self.gui.add_markdown("")
        self.holding: np.ndarray | None = None
        self.moving: np.ndarray | None = None
        self._demo_poses: deque[np.ndarray] = deque(maxlen=3)
        self.on("pose", self._note)
        self.on("settled", lambda _: self.update())
        self.on("load", lambda _: self.update())
        self.update()

    def _note(self, change) -> None:
        # The demonstration's last poses give the motion's rates (a pose by hand ends it).
        if change.source == "demo":
            self._demo_poses.append(self.state.pose.copy())
        else:
            self._demo_poses.clear()

    def update(self) -> None:
        """Recompute for the current pose and load."""
        state, ps = self.state, self.state.pose_state
        with np.errstate(invalid="ignore", divide="ignore"):
            try:
                holding = holding_efforts(
                    state.design, state.massprops, ps.pose, jacobians=(ps.jx, ps.jq)
                )
                moving = (
                    moving_efforts(state.design, state.massprops, self._demo_poses, DEMO_RATE)
                    if len(self._demo_poses) == 3
                    else None
                )
            except (ValueError, np.linalg.LinAlgError):
                holding = moving = None
        if holding is None or not np.all(np.isfinite(holding)):
            self.holding = self.moving = None
            self.table.content = "Efforts: not defined at this pose (singular)"
            return
        self.holding, self.moving = holding, moving
        self.table.content = efforts_table(holding, moving)
