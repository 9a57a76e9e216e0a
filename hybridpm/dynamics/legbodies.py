"""Motion of the leg bodies (cylinder and rod) from the motion of the platform anchors.

A leg runs from its U-joint centre B to its platform anchor A, with length L and unit
direction u.  The cylinder is fixed to the U-joint cross, the rod slides in it, so both turn
with the angular velocity omega of the leg, which a U-joint confines to the plane of its two
axes (the fixed radial axis e1 and the normal of the leg plane): omega is u x udot plus the
spin about u that cancels its component along the in-plane direction w perpendicular to e1,

    omega = (u x Adot + kappa ((u x Adot) . e1) u) / L,   kappa = c / (1 - c^2),  c = u . e1.

With pz = (1 - u u^T) Adot / L (which is udot), the centres of mass move with
v_cyl = offset_cyl pz and v_rod = Adot - offset_rod pz.  All these are linear in the anchor
velocity Adot, which is what the functions here take; arrays carry the legs in actuator order
on axis 1 and any number of velocity vectors on axis 2: (N, 6, K, 3).
"""

from __future__ import annotations

import numpy as np

from ..model.vec3 import cross, dot


class LegFrames:
    """Directions and lengths of the six legs of a batch, from the leg vectors A - B.

    Parameters
    ----------
    legs : array (N, 6, 3)
        Leg vectors in actuator order (motor legs 1, 3, 5, then piston legs 2, 4, 6).
    axes : array (6, 3)
        The first U-joint axes e1 in actuator order (radial in the thesis design).
    """

    __slots__ = ("u", "length", "_e1", "_c", "_kappa")

    def __init__(self, legs: np.ndarray, axes: np.ndarray):
        length = np.linalg.norm(legs, axis=-1)[:, :, None, None]
        self.u = legs[:, :, None, :] / length
        self.length = length
        self._e1 = axes[None, :, None, :]
        self._c = dot(self.u, self._e1, keepdims=True)
        self._kappa = self._c / (1 - self._c**2)

    def rates(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(pz, omega) for anchor velocities z (N, 6, K, 3): udot and the leg angular velocity."""
        u, length = self.u, self.length
        pz = (z - u * dot(u, z, keepdims=True)) / length
        y = cross(u, z)
        omega = (y + self._kappa * dot(y, self._e1, keepdims=True) * u) / length
        return pz, omega

    def rate_derivatives(self, x: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Derivatives of :meth:`rates` (z held fixed) when the anchors move by x (N, 6, K, 3)."""
        u, length, c = self.u, self.length, self._c
        pz, omega = self.rates(z)
        px = pz if x is z else self.rates(x)[0]  # du for the anchor displacement x
        dlen = dot(u, x, keepdims=True) / length  # dL / L
        dpz = -dlen * pz - (px * dot(u, z, keepdims=True) + u * dot(px, z, keepdims=True)) / length
        y = cross(u, z)
        dy = cross(px, z)
        big_x = dot(y, self._e1, keepdims=True)
        dkappa = (1 + c**2) / (1 - c**2) ** 2 * dot(px, self._e1, keepdims=True)
        domega_l = (
            dy
            + (dkappa * big_x + self._kappa * dot(dy, self._e1, keepdims=True)) * u
            + self._kappa * big_x * px
        )
        domega = domega_l / length - dlen * omega
        return dpz, domega

    def anchor_forces(self, cyl_force, rod_force, moment, cyl_offset: float, rod_offset: float):
        """Forces at the anchors with the power of body wrenches: the transpose of :meth:`rates`.

        ``cyl_force``, ``rod_force`` (forces at the centres of mass) and ``moment`` (on the
        leg, both bodies together), arrays (N, 6, K, 3); returns f (N, 6, K, 3) with
        f . z = F_cyl . v_cyl + F_rod . v_rod + moment . omega for every anchor velocity z.
        """
        u, length = self.u, self.length
        radial = cyl_offset * cyl_force - rod_offset * rod_force
        spin = moment + self._kappa * dot(u, moment, keepdims=True) * self._e1
        return rod_force + (radial - u * dot(u, radial, keepdims=True) + cross(spin, u)) / length
