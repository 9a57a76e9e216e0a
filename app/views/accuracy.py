"""The accuracy ellipsoid at the platform: the 1-sigma position error for given motor and
piston sigmas (:func:`hybridpm.analysis.accuracy.ellipsoid_from_jacobian` on the pose
state's forward Jacobian), drawn enlarged at the platform centre, with the worst cases."""

from __future__ import annotations

import math

import numpy as np

from hybridpm.analysis.accuracy import DEFAULT_PISTON_SIGMA, ErrorEllipsoid, ellipsoid_from_jacobian

from ..binding import SETTLE
from .base import View
from .ellipsoid import DrawnEllipsoid
from .shapes import exaggeration

ELLIPSOID_COLOR = (190, 60, 220)
ELLIPSOID_OPACITY = 0.6
#: Default 1-sigma motor error (deg); the piston default is the core's (mm).
DEFAULT_MOTOR_SIGMA_DEG = 0.01
#: Largest semi-axis of the drawn ellipsoid, as a fraction of the inner radius: big enough
#: to stand out of the platform plate, under which a flat ellipsoid would hide.
ELLIPSOID_SIZE = 0.5


def describe_accuracy(e: ErrorEllipsoid, factor: float | None) -> str:
    """The accuracy text: 1-sigma semi-axes, worst cases and the drawing's enlargement."""
    pos = ", ".join(f"{a:.3g}" for a in e.position_axes)
    ori = ", ".join(f"{math.degrees(a):.3g}" for a in e.orientation_axes)
    drawn = f"drawn enlarged {factor:g}×" if factor is not None else "zero: nothing to draw"
    return "  \n".join(
        [
            f"**Worst-case error**: position {e.position_worst:.4g} mm, orientation "
            f"{math.degrees(e.orientation_worst):.4g}°",
            f"**1-sigma semi-axes**: position {pos} mm; orientation {ori}°",
            f"**Ellipsoid** (1-sigma position error): {drawn}",
        ]
    )


def sigma_value(label: str, value, unit: str) -> float:
    """A sigma box's value; ValueError unless a finite number >= 0."""
    s = float(value)
    if not (math.isfinite(s) and s >= 0.0):
        raise ValueError(f"{label} must be a finite number >= 0 {unit}, got {s:g}")
    return s


class AccuracyView(View):
    """``Accuracy at the platform``: the sigmas, ``Update live``, ``Show ellipsoid``,
    ``Update ellipsoid`` and the text.

    Attributes
    ----------
    ellipsoid : ErrorEllipsoid or None
        At the pose of the last update (None at a singular pose).
    factor : float or None
        The enlargement of the drawn ellipsoid (None when nothing is drawn).
    sigmas : tuple (float, float)
        The accepted motor (deg) and piston (mm) sigmas.
    """

    def build(self) -> None:
        gui = self.gui
        self.ellipsoid: ErrorEllipsoid | None = None
        self.factor: float | None = None
        self.sigmas = (DEFAULT_MOTOR_SIGMA_DEG, DEFAULT_PISTON_SIGMA)
        with gui.add_folder("Accuracy at the platform"):
            self.motor_sigma = gui.add_number(
                "Motor sigma (deg)",
                self.sigmas[0],
                step=0.001,
                hint="1-sigma error of each motor angle (>= 0)",
            )
            self.piston_sigma = gui.add_number(
                "Piston sigma (mm)",
                self.sigmas[1],
                step=0.001,
                hint="1-sigma error of each piston length (>= 0)",
            )
            for handle, label, unit in (
                (self.motor_sigma, "Motor sigma", "deg"),
                (self.piston_sigma, "Piston sigma", "mm"),
            ):
                self.bind.on_change(
                    handle,
                    self._on_sigma,
                    settle=SETTLE,
                    valid=lambda v, label=label, unit=unit: sigma_value(label, v, unit),
                )
            self.live = gui.add_checkbox(
                "Update live", True, hint="recompute the ellipsoid at every pose change"
            )
            self.bind.on_change(self.live, lambda: self.live.value and self.update())
            self.show_ellipsoid = gui.add_checkbox("Show ellipsoid", True)
            self.bind.on_change(
                self.show_ellipsoid,
                lambda: setattr(self.frame, "visible", bool(self.show_ellipsoid.value)),
            )
            self.button = gui.add_button("Update ellipsoid")
            self.bind.on_click(self.button, self.update)
            self.text = gui.add_markdown("")
        self.drawing = DrawnEllipsoid(self.scene, "/accuracy", ELLIPSOID_COLOR, ELLIPSOID_OPACITY)
        self.frame, self.mesh = self.drawing.frame, self.drawing.mesh
        self.on("settled", lambda _: self.live.value and self.update())
        self.update()

    def _on_sigma(self) -> None:
        try:
            sigmas = (
                sigma_value("Motor sigma", self.motor_sigma.value, "deg"),
                sigma_value("Piston sigma", self.piston_sigma.value, "mm"),
            )
        except ValueError as exc:
            self.state.warn("Invalid sigma", f"{exc}; the previous values are kept")
            with self.bind.quietly():
                self.motor_sigma.value, self.piston_sigma.value = self.sigmas
            return
        self.sigmas = sigmas
        self.update()

    def update(self) -> None:
        """The ellipsoid at the current pose for the accepted sigmas: text and drawing."""
        ps = self.state.pose_state
        J = ps.forward_jacobian
        motor, piston = self.sigmas
        e = (
            None
            if J is None
            else ellipsoid_from_jacobian(J, [math.radians(motor)] * 3 + [piston] * 3)
        )
        if e is None or not np.all(np.isfinite(e.covariance)):
            self.ellipsoid = self.factor = None
            self.text.content = "**Singular pose**: the platform error is unbounded here."
            self.drawing.hide()
            return
        self.ellipsoid = e
        largest = float(e.position_axes[0])
        target = ELLIPSOID_SIZE * ps.design.inner_radius
        self.factor = exaggeration(largest, target) if largest > 0 else None
        self.text.content = describe_accuracy(e, self.factor)
        if self.factor is None:
            self.drawing.hide()
            return
        self.drawing.draw(ps.pose[:3], e.position_axes, e.position_directions, self.factor, target)
