"""The stiffness of the platform held by elastic actuators at the current pose.

- :class:`StiffnessReadoutView` (above the modes, under the live efforts): the weakest
  translational and rotational stiffness and the deflection under the weight of the
  Dynamics tab's platform and payload, two lines updated with every settled pose.
- :class:`StiffnessView` (the Analyse mode's *Stiffness* tab): the actuator stiffnesses,
  the principal stiffnesses and deflections in full, and the translational compliance
  ellipsoid drawn at the platform for a load of a chosen size, enlarged to a visible size.

Both read the session's one readout of the pose (:attr:`SessionState.stiffness_readout`,
from the pose state's Jacobians).  Stiffnesses stay in SI and are shown with SI prefixes.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from hybridpm.analysis.stiffness_views import StiffnessReadout
from hybridpm.model.units import DEFAULT_LENGTH_UNIT, length_scale

from ..binding import SETTLE
from ..state.pose import PoseState
from ..state.stiffness import LABELS
from .accuracy import ELLIPSOID_SIZE
from .base import View
from .ellipsoid import DrawnEllipsoid
from .shapes import exaggeration

ELLIPSOID_COLOR = (20, 150, 140)
ELLIPSOID_OPACITY = 0.6
#: Default size of the load whose deflections the compliance ellipsoid shows (N).
DEFAULT_ELLIPSOID_LOAD = 1000.0
#: Near a first-kind singularity the compliance grows without bound along one direction:
#: the enlargement then follows the other axes, and the drawing is clipped at this many
#: times the ellipsoid's usual size.
CLIP = 3.0
#: A deflection beyond this fraction of the characteristic length (position plus that
#: length times the angle) leaves the small-displacement range: the load has found an
#: equilibrium far from the pose (near a first-kind singularity).
FAR = 0.05
#: Relative size below which a negative stiffness is rounding (of the stiffest direction).
ZERO = 1e-9
_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"))


def _prefix(magnitude: float) -> tuple[float, str]:
    """The SI prefix (its factor and symbol) to show a magnitude >= 0 with."""
    if magnitude == 0.0:
        return 1.0, ""
    return next(((f, p) for f, p in _PREFIXES if magnitude >= f * (1 - 1e-12)), _PREFIXES[-1])


def si_text(value: float, unit: str, digits: int = 3) -> str:
    """``value`` (SI) with ``digits`` significant digits and an SI prefix: 1.74e8 N/m is
    "174 MN/m", 3.35e-6 m is "3.35 µm"."""
    if not math.isfinite(value):
        return "unbounded" if math.isinf(value) else "not defined"
    rounded = float(f"{value:.{digits}g}")
    factor, prefix = _prefix(abs(rounded))
    return f"{rounded / factor:.{digits}g} {prefix}{unit}"


def vector_text(values, unit: str, like: np.ndarray | None = None) -> str:
    """A 3-vector (SI) with one prefix for its largest component: "(0.06, 0.01, -3.35) µm";
    or for the largest of ``like`` (when not all zero), so that rows compare at a glance."""
    v = np.asarray(values, dtype=float)
    largest = float(np.max(np.abs(v)))
    if not math.isfinite(largest):
        return "not defined"
    reference = 0.0 if like is None else float(np.max(np.abs(like)))
    factor, prefix = _prefix(reference if math.isfinite(reference) and reference else largest)
    return "(" + ", ".join(f"{c / factor + 0.0:.3g}" for c in v) + f") {prefix}{unit}"


def tidy(deflections, length: float, scale: float | None = None) -> np.ndarray:
    """Deflections (..., 6) (m, rad) with the components below the rounding level of
    ``scale`` (by default their own largest; rotations weighted by ``length`` m) at 0."""
    d = np.array(deflections, dtype=float)
    weighted = np.abs(d) * np.array([1.0] * 3 + [length] * 3)
    if scale is None:
        scale = float(np.max(weighted, initial=0.0))
    d[weighted < ZERO * scale] = 0.0
    return d


def characteristic_length(ps: PoseState) -> float:
    """The design's characteristic length in m (rotations weigh like it)."""
    return ps.design.characteristic_length * length_scale(DEFAULT_LENGTH_UNIT)


def undefined(ps: PoseState, r: StiffnessReadout) -> str:
    """Why the stiffness of a pose is not shown ("" when it is)."""
    if ps.kind == "first kind":
        return "singular pose (first kind): the platform moves with the actuators locked"
    if ps.kind != "none":
        return f"singular pose ({ps.kind}): a motor leg lies on its axis"
    if not (math.isfinite(r.min_translational) and math.isfinite(r.min_rotational)):
        return "not defined at this pose"
    d, length = r.deflection, characteristic_length(ps)
    moved = float(np.linalg.norm(d[:3]) + length * np.linalg.norm(d[3:]))
    if moved > FAR * length:
        return (
            f"no equilibrium near this pose: the load moves the platform "
            f"{si_text(float(np.linalg.norm(d[:3])), 'm')} and turns it "
            f"{si_text(float(np.linalg.norm(d[3:])), 'rad')} (near a singularity)"
        )
    return ""


def readout_text(ps: PoseState, r: StiffnessReadout, weight: float) -> str:
    """The two lines above the modes: the weakest stiffnesses and the deflection under a
    weight of ``weight`` N (0: unloaded)."""
    why = undefined(ps, r)
    if why:
        return f"**Stiffness**: {why}"
    lines = [
        f"**Weakest stiffness**: {si_text(r.min_translational, 'N/m')}, "
        f"{si_text(r.min_rotational, 'N m/rad')}"
    ]
    if weight == 0.0:
        lines.append("**Deflection**: no load (platform and payload masses are zero)")
    elif not np.all(np.isfinite(r.deflection)):
        lines.append(f"**Deflection** under {si_text(weight, 'N')}: no equilibrium found")
    else:
        d = tidy(r.deflection, characteristic_length(ps))
        lines.append(
            f"**Deflection** under {si_text(weight, 'N')}: "
            f"{si_text(float(np.linalg.norm(d[:3])), 'm')}, "
            f"{si_text(float(np.linalg.norm(d[3:])), 'rad')}"
        )
    return "  \n".join(lines)


class StiffnessReadoutView(View):
    """``Stiffness``: two lines under the live efforts, on every settled pose, load change
    and actuator stiffness change."""

    def build(self) -> None:
        with self.gui.add_folder("Stiffness", expand_by_default=False):
            self.text = self.gui.add_markdown("")
        for kind in ("settled", "load", "stiffness"):
            self.on(kind, lambda _: self.update())
        self.update()

    def update(self) -> None:
        state = self.state
        weight = float(np.linalg.norm(state.platform_load.total_force))
        self.text.content = readout_text(state.pose_state, state.stiffness_readout, weight)


def principal_text(r: StiffnessReadout, length: float) -> str:
    """The principal stiffnesses, weakest first with its direction, and the deflections
    (``length`` the characteristic length, m)."""
    c = r.compliance
    lines = []
    for name, values, directions, unit in (
        ("Translational", c.translational_stiffness, c.translational_directions, "N/m"),
        ("Rotational", c.rotational_stiffness, c.rotational_directions, "N m/rad"),
    ):
        weakest = ", ".join(f"{d + 0.0:.3f}" for d in np.round(directions[:, 0], 3))
        stiffnesses = ", ".join(si_text(v, unit) for v in values)
        lines.append(f"**{name}**: {stiffnesses}; the weakest along ({weakest})")
    exact = tidy(r.deflection, length)
    scale = float(np.max(np.abs(exact) * np.array([1.0] * 3 + [length] * 3), initial=0.0))
    for name, d in (
        ("Deflection", exact),
        ("linear estimate", tidy(r.deflection_linear, length, scale)),
        ("exact - linear", tidy(r.deflection - r.deflection_linear, length, scale)),
    ):
        moved, turned = vector_text(d[:3], "m", exact[:3]), vector_text(d[3:], "rad", exact[3:])
        lines.append(f"**{name}**: {moved}, {turned}")
    return "  \n".join(lines)


def load_value(value) -> float:
    """The ellipsoid's load (N); ValueError unless a finite number > 0."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"Ellipsoid load must be a number (N), got {value!r}") from None
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"Ellipsoid load must be a finite number > 0 N, got {f:g}")
    return f


class StiffnessView(View):
    """``Stiffness``: motor and piston stiffness, the principal stiffnesses and deflections,
    ``Show compliance ellipsoid`` and ``Ellipsoid load (N)``.

    Attributes
    ----------
    factor : float or None
        The enlargement of the drawn ellipsoid (None when nothing is drawn).
    axes : array (3,) or None
        The semi-axes drawn before enlargement (design unit): the deflections under the
        ellipsoid's load along the principal directions, clipped near a first-kind
        singularity.
    clipped : bool
        True when an axis was clipped.
    load : float
        The accepted ellipsoid load (N).
    """

    title = "Stiffness"
    icon = viser.Icon.WEIGHT

    def build(self) -> None:
        gui = self.gui
        state = self.state
        self.factor: float | None = None
        self.axes: np.ndarray | None = None
        self.clipped = False
        self.load = DEFAULT_ELLIPSOID_LOAD
        with gui.add_folder("Actuator stiffness"):
            gui.add_markdown(
                "The actuators as springs, joints ideal; the platform carries the weight of "
                "the *Dynamics* tab's platform and payload."
            )
            self.boxes = {}
            for field, (label, unit, hint) in LABELS.items():
                box = gui.add_number(
                    f"{label} ({unit})", getattr(state.stiffness, field), step=1e6, hint=hint
                )
                self.bind.on_change(
                    box,
                    lambda field=field: self._on_box(field),
                    settle=SETTLE,
                    valid=lambda v, field=field: state.stiffness.changed(field, v),
                )
                self.boxes[field] = box
            self.principal = gui.add_markdown("")
        with gui.add_folder("Compliance ellipsoid"):
            self.show_ellipsoid = gui.add_checkbox(
                "Show compliance ellipsoid",
                False,
                hint="the platform's deflections under a force of the given size, every direction",
            )
            self.bind.on_change(self.show_ellipsoid, self._on_show)
            self.load_box = gui.add_number(
                "Ellipsoid load (N)", self.load, step=1.0, hint="size of the force (> 0)"
            )
            self.bind.on_change(self.load_box, self._on_load, settle=SETTLE, valid=load_value)
            self.text = gui.add_markdown("")
        self.drawing = DrawnEllipsoid(self.scene, "/compliance", ELLIPSOID_COLOR, ELLIPSOID_OPACITY)
        self.drawing.frame.visible = False
        for kind in ("settled", "load", "stiffness"):
            self.on(kind, lambda _: self.update())
        self.update()

    def _on_box(self, field: str) -> None:
        box = self.boxes[field]
        self.attempt(
            "Invalid stiffness",
            lambda: self.state.set_stiffness(field, box.value),
            lambda: self.bind.write(box, getattr(self.state.stiffness, field)),
        )

    def _on_load(self) -> None:
        def accept() -> None:
            self.load = load_value(self.load_box.value)
            self.update()

        self.attempt(
            "Invalid ellipsoid load", accept, lambda: self.bind.write(self.load_box, self.load)
        )

    def _on_show(self) -> None:
        self.drawing.frame.visible = bool(self.show_ellipsoid.value)
        self.update()

    def update(self) -> None:
        """The text and, when shown, the ellipsoid of the current pose."""
        ps, r = self.state.pose_state, self.state.stiffness_readout
        why = undefined(ps, r)
        self.principal.content = (
            f"**Stiffness**: {why}" if why else principal_text(r, characteristic_length(ps))
        )
        if self.show_ellipsoid.value:
            self._draw(ps, r, why)
        else:
            self._hide("")

    def _draw(self, ps: PoseState, r: StiffnessReadout, why: str) -> None:
        c = r.compliance
        stiffness = c.translational_stiffness
        # Drawn (clipped) at a first-kind pose as long as the compliance is defined there.
        if (why and ps.kind != "first kind") or np.isnan(stiffness).any():
            self._hide(f"not drawn: {why or 'not defined at this pose'}")
            return
        # Rounding leaves the weakest stiffness a hair below zero at a first-kind pose.
        if stiffness[0] < -ZERO * stiffness[2]:
            self._hide("not drawn: the loaded platform is unstable here")
            return
        target = ELLIPSOID_SIZE * ps.design.inner_radius
        # Deflections under the load (design unit), largest first; infinite along a
        # first-kind singularity's locked motion.
        with np.errstate(divide="ignore"):
            axes = self.load / np.maximum(stiffness, 0.0) / length_scale(DEFAULT_LENGTH_UNIT)
        near_first = ps.near in ("first kind", "combined") or not np.isfinite(axes[0])
        reference = float(axes[1] if near_first else axes[0])
        if not (math.isfinite(reference) and reference > 0):
            self._hide(f"not drawn: {why or 'not defined at this pose'}")
            return
        self.factor = exaggeration(reference, target)
        self.axes = np.minimum(axes, CLIP * target / self.factor)
        self.clipped = bool(np.any(self.axes < axes))
        self.drawing.draw(ps.pose[:3], self.axes, c.translational_directions, self.factor, target)
        semi = ", ".join(si_text(a * length_scale(DEFAULT_LENGTH_UNIT), "m") for a in axes)
        lines = [
            f"**Under {si_text(self.load, 'N')}**: semi-axes {semi} (largest first); "
            f"drawn enlarged {self.factor:g}×"
        ]
        if self.clipped:
            lines.append(
                f"*Clipped* at {CLIP:g} times the drawing's size: near a first-kind "
                "singularity the platform gives without bound along the weakest direction."
            )
        self.text.content = "  \n".join(lines)

    def _hide(self, why: str) -> None:
        self.factor = self.axes = None
        self.clipped = False
        self.drawing.hide()
        self.text.content = f"**Compliance ellipsoid** {why}" if why else ""
