"""Kinematics: closed-form inverse, Jacobians and singularities, numerical forward,
path tracking and sweeps, the thesis's screw formulation, trajectories and the
demonstration's motions.

- :mod:`.inverse`: closed-form IK (thesis eq. 4.5), leg joints, reachability.
- :mod:`.jacobian`: J_x, J_q, velocities, singularity classes, conditioning.
- :mod:`.forward`: Newton-Raphson FK, assembly modes.
- :mod:`.tracking`, :mod:`.sweep`: path-tracking FK, the thesis's actuator sweeps.
- :mod:`.screw`: Plücker screws and the 12-unknown thesis FK (the independent check).
- :mod:`.trajectory`: platform motions with their twists; :mod:`.motion`: random segments.
"""

from .forward import FKResult, assembly_modes, forward_kinematics
from .inverse import inverse_kinematics, leg_joints, reachability
from .jacobian import (
    conditioning,
    constraint_jacobians,
    forward_jacobian,
    forward_velocity,
    inverse_jacobian,
    inverse_velocity,
    singularity,
)

__all__ = [
    "FKResult",
    "assembly_modes",
    "conditioning",
    "constraint_jacobians",
    "forward_jacobian",
    "forward_kinematics",
    "forward_velocity",
    "inverse_jacobian",
    "inverse_kinematics",
    "inverse_velocity",
    "leg_joints",
    "reachability",
    "singularity",
]
