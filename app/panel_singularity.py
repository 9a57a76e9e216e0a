"""Live singularity class and conditioning of the current pose, with a coloured bar.

Shown in a folder above the tabs, so it stays in sight whichever tab is open, and updated
by a pose hook: one Jacobian evaluation, one singularity test and one SVD per pose change.
"""

from __future__ import annotations

import numpy as np

from hybridpm import constraint_jacobians
from hybridpm.kinematics.jacobian import (
    SINGULARITY_CLASSES,
    SINGULARITY_TOL,
    conditioning_from,
    singularity_codes,
)

#: Inverse condition number below which the pose counts as near a singularity (warning).
NEAR = 0.05
#: Inverse condition number below which the bar turns from green to orange.
CAUTION = 0.1
#: Growing relative tolerances tried to name the kind of singularity a pose is near.
KIND_TOLERANCES = (0.1, 0.3, 1.0)

GREEN, ORANGE, RED = "green", "orange", "red"


def nearest_kind(jx: np.ndarray, motor_jq: np.ndarray, length: float) -> str:
    """The kind of singularity a pose is closest to: the first class flagged as the
    tolerance of :func:`hybridpm.jacobian.singularity_codes` grows.

    ``jx`` (6, 6) and ``motor_jq`` (3,) are the constraint Jacobian and the motor entries of
    J_q at the pose; ``length`` the characteristic length.
    """
    for tol in KIND_TOLERANCES:
        code = singularity_codes(jx[None], motor_jq[None], length, tol)[0]
        if code:
            return SINGULARITY_CLASSES[code]
    return "none"


def bar_color(inverse_condition: float) -> str:
    """Colour of the conditioning bar: green, orange below :data:`CAUTION`, red below
    :data:`NEAR`."""
    if inverse_condition < NEAR:
        return RED
    return ORANGE if inverse_condition < CAUTION else GREEN


class SingularityReadout:
    """The class, the inverse condition number with its bar, and a warning near a singularity.

    Attributes
    ----------
    kind : str
        Singularity class of the current pose (:func:`hybridpm.singularity`).
    inverse_condition : float
        Inverse condition number of the homogeneous Jacobian (1 best, 0 singular).
    near : str
        Kind of the singularity the pose is near, "" when it is not near one.
    """

    def __init__(self, session):
        self.session = session
        gui = session.client.gui
        # Just above the tab group: always in sight.
        with gui.add_folder("Singularity", order=session.tabs.order - 0.5):
            self.text = gui.add_markdown("")
            self.bar = gui.add_progress_bar(0.0, color=GREEN)
            self.warning = gui.add_markdown("")
        self.kind = "none"
        self.inverse_condition = float("nan")
        self.near = ""
        self.update()
        session.on_pose_change.append(self.update)

    def update(self) -> None:
        """Recompute for the session's pose (a pose hook: cheap, lock held)."""
        s = self.session
        design = s.design
        length = design.characteristic_length
        with np.errstate(invalid="ignore", divide="ignore"):
            jx, jq = constraint_jacobians(design, s.pose, s.actuators)
        inv_cond = float(conditioning_from(jx, jq, length)[0])
        kind = SINGULARITY_CLASSES[
            singularity_codes(jx[None], jq[None, :3], length, SINGULARITY_TOL)[0]
        ]
        near = ""
        if kind != "none":
            near = kind
        elif inv_cond < NEAR:
            near = nearest_kind(jx, jq[:3], length)
        entering = near and not self.near
        self.kind, self.inverse_condition, self.near = kind, inv_cond, near
        message = self.message()
        with s.client.atomic():
            self.text.content = (
                f"**Class**: {kind} &nbsp; **Inverse condition number**: {inv_cond:.3f}"
            )
            self.bar.value = float(np.clip(100.0 * inv_cond, 0.0, 100.0))
            self.bar.color = bar_color(inv_cond)
            self.warning.content = f"**Warning**: {message}" if message else ""
        if entering:
            s.say(f"Warning: {message}")
            s.client.add_notification(
                "Near a singularity", message, color="yellow", auto_close_seconds=5.0
            )

    def message(self) -> str:
        """The warning for the current pose, "" when it is not near a singularity."""
        if self.kind != "none":
            return f"The pose is at {_named(self.kind)}"
        if self.near:
            return (
                f"The pose is near {_named(self.near)} "
                f"(inverse condition number {self.inverse_condition:.3f} < {NEAR:g})"
            )
        return ""


def _named(kind: str) -> str:
    if kind == "none":  # no class even at the widest tolerance: say only that it is near
        return "a singularity"
    if kind == "combined":
        return "a combined singularity (first and second kind)"
    return f"a singularity of the {kind}"


def build(session) -> None:
    """Add the singularity readout to a session (``session.singularity_readout``)."""
    session.singularity_readout = SingularityReadout(session)
