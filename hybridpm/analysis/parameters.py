"""A built machine's geometry as a parameter vector, and its identification Jacobian.

The vector is taken about a reference design (the nominal machine) and holds absolute
values, leg by leg, then the actuator offsets, then (optionally) the motor-axis tilts:

- ``legV.base.*``: the U-joint centre B_v.  On a motor leg (1, 3, 5) its components along
  the reference leg frame (u, e1, e2) of :mod:`hybridpm.model.derived` (``axial``, ``e1``,
  ``e2``), because a motor reading cannot see B_v slide along its own axis: ``axial`` is
  the one unidentifiable coordinate of the leg, and in this frame it is one parameter.  On
  a piston leg its ``x``, ``y``, ``z``.
- ``legV.platform.x|y|z``: the spherical-joint centre p_v in the platform frame.
- ``motorK.offset`` (radians), ``pistonK.offset`` (length): reading = geometric + offset.
- with ``axes=True``, ``legV.axis.e1|e2`` for the motor legs: the axis direction is
  u0 + t1 e1 + t2 e2 (normalised) for tilts t1, t2 (radians to first order).  The piston
  legs' first U-joint axes carry no kinematics (a piston reads a distance) and are not
  parameters.

That is 6 x 7 = 42 parameters, 48 with the axes.  Lengths are in the design unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..kinematics.inverse import inverse_kinematics
from ..model.design import Design, LegGeometry
from ..model.legs import ACTUATOR_LEGS, MOTOR_LEGS
from ..model.pose import as_batch, rotation_matrix, wrap_reading
from ..model.vec3 import over_length

#: Step of the central differences of the axis-tilt columns (radians).
_AXIS_STEP = 1e-6


@dataclass(frozen=True, eq=False)
class GeometryParameters:
    """The parametrisation of a machine about ``reference`` (see the module docstring)."""

    reference: Design
    axes: bool = False

    @cached_property
    def names(self) -> tuple[str, ...]:
        """Parameter names, in vector order."""
        out = []
        for v in range(6):
            base = ("axial", "e1", "e2") if v in MOTOR_LEGS else ("x", "y", "z")
            out += [f"leg{v + 1}.base.{c}" for c in base]
            out += [f"leg{v + 1}.platform.{c}" for c in "xyz"]
        out += [f"motor{k}.offset" for k in (1, 2, 3)] + [f"piston{k}.offset" for k in (1, 2, 3)]
        if self.axes:
            out += [f"leg{v + 1}.axis.{c}" for v in MOTOR_LEGS for c in ("e1", "e2")]
        return tuple(out)

    @property
    def size(self) -> int:
        """Number of parameters (42, or 48 with the axes)."""
        return len(self.names)

    @property
    def structural_rank(self) -> int:
        """Parameters that measurements can identify at best: all but the motor legs'
        axial base coordinates."""
        return self.size - len(MOTOR_LEGS)

    @cached_property
    def is_angle(self) -> np.ndarray:
        """True (n,) for the parameters in radians (motor offsets, axis tilts)."""
        return np.array([n.startswith("motor") or ".axis." in n for n in self.names])

    @cached_property
    def priority(self) -> np.ndarray:
        """Column order in which parameters are kept when some are redundant: every other
        parameter first, the motor legs' axial base coordinates last."""
        axial = np.array([n.endswith(".base.axial") for n in self.names])
        return np.concatenate([np.flatnonzero(~axial), np.flatnonzero(axial)])

    @cached_property
    def _frames(self) -> np.ndarray:
        """Reference leg frames (6, 3, 3): rows u, e1, e2 of every leg."""
        d = self.reference.derived
        return np.stack([d.joint_axes, d.tangents, d.normals], axis=1)

    def values(self, design: Design) -> np.ndarray:
        """The parameter vector (n,) of any design (its base points, anchors, offsets and,
        with ``axes``, its motor axes) in this parametrisation."""
        d = design.derived
        out = np.empty(self.size)
        for v in range(6):
            B = d.base_points[v]
            out[6 * v : 6 * v + 3] = self._frames[v] @ B if v in MOTOR_LEGS else B
            out[6 * v + 3 : 6 * v + 6] = d.platform_points[v]
        out[36:42] = d.offsets
        if self.axes:
            u = d.joint_axes[MOTOR_LEGS]
            f = self._frames[MOTOR_LEGS]
            along = np.einsum("ki,ki->k", u, f[:, 0])
            tilts = np.stack(
                [np.einsum("ki,ki->k", u, f[:, 1]), np.einsum("ki,ki->k", u, f[:, 2])], 1
            )
            out[42:] = (tilts / along[:, None]).ravel()
        return out

    def geometry(self, values) -> LegGeometry:
        """The LegGeometry of a parameter vector (n,)."""
        x = np.asarray(values, dtype=float)
        if x.shape != (self.size,):
            raise ValueError(f"values must have shape ({self.size},), got {x.shape}")
        rows = x[:36].reshape(6, 2, 3)
        base = rows[:, 0].copy()
        base[MOTOR_LEGS] = np.einsum("kc,kci->ki", base[MOTOR_LEGS], self._frames[MOTOR_LEGS])
        axes = np.array(self.reference.derived.joint_axes)
        if self.axes:
            f = self._frames[MOTOR_LEGS]
            t = x[42:].reshape(3, 2)
            axes[MOTOR_LEGS] = f[:, 0] + t[:, :1] * f[:, 1] + t[:, 1:] * f[:, 2]
        return LegGeometry(
            base_points=base, platform_points=rows[:, 1], joint_axes=axes, actuator_offsets=x[36:42]
        )

    def design(self, values) -> Design:
        """The reference design with the geometry of a parameter vector (n,)."""
        return self.reference.with_changes(geometry=self.geometry(values))

    def readings(self, values, poses) -> np.ndarray:
        """Actuator readings (N, 6) of the machine ``values`` at poses (N, 6)."""
        return inverse_kinematics(self.design(values), poses)

    def jacobian(self, values, poses) -> np.ndarray:
        """Identification Jacobian d readings / d values, shape (N, 6, n), actuator rows.

        Analytic for the points and offsets; central differences for the axis tilts.
        """
        x = np.asarray(values, dtype=float)
        arr, _ = as_batch(poses, 6)
        design = self.design(x)
        d = design.derived
        R = rotation_matrix(arr)
        legs = np.einsum("nij,vj->nvi", R, d.platform_points) + arr[:, None, :3] - d.base_points
        grad = np.empty_like(legs)  # d reading / d leg vector, leg order
        m = MOTOR_LEGS
        a = np.einsum("nki,ki->nk", legs[:, m], d.tangents[m])
        b = np.einsum("nki,ki->nk", legs[:, m], d.normals[m])
        rho2 = (a * a + b * b)[..., None]
        # A motor reading has no derivative on its axis (rho = 0), a piston's none at zero
        # length: NaN there.
        grad[:, m] = over_length(a[..., None] * d.normals[m] - b[..., None] * d.tangents[m], rho2)
        p = np.setdiff1d(np.arange(6), m)
        grad[:, p] = over_length(legs[:, p], np.linalg.norm(legs[:, p], axis=-1, keepdims=True))
        out = np.zeros((arr.shape[0], 6, self.size))
        for k, v in enumerate(ACTUATOR_LEGS):
            g = grad[:, v]
            out[:, k, 6 * v : 6 * v + 3] = -(g @ self._frames[v].T if v in m else g)
            out[:, k, 6 * v + 3 : 6 * v + 6] = np.einsum("ni,nij->nj", g, R)
            out[:, k, 36 + k] = 1.0
        for j in range(42, self.size):
            step = np.zeros(self.size)
            step[j] = _AXIS_STEP
            diff = self.readings(x + step, arr) - self.readings(x - step, arr)
            diff[:, :3] = wrap_reading(diff[:, :3])
            out[:, :, j] = diff / (2 * _AXIS_STEP)
        return out

    def canonical(self, design: Design) -> Design:
        """The same machine with every motor leg's base point slid along its own axis to the
        reference's axial coordinate: the gauge in which the calibration reports it.

        A motor reading does not change when B_v slides along u_v, so both designs give the
        same readings at every pose (up to rounding).
        """
        d = design.derived
        base = np.array(d.base_points)
        for v in MOTOR_LEGS:
            u, u0 = d.joint_axes[v], self._frames[v, 0]
            target = self.reference.derived.base_points[v] @ u0
            base[v] += (target - base[v] @ u0) / (u @ u0) * u
        g = design.geometry or LegGeometry()
        return design.with_changes(
            geometry=LegGeometry(base, g.platform_points, g.joint_axes, g.actuator_offsets)
        )
