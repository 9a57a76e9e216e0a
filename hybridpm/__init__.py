"""hybridpm: kinematics, singularities and dynamics of the hybrid 6-DOF parallel manipulator.

Lengths are in one unit (the unit of the design's radii), angles in radians, unless a
function says otherwise.
"""

from .kinematics.forward import FKResult, assembly_modes, forward_kinematics
from .kinematics.inverse import inverse_kinematics, leg_joints, reachability
from .kinematics.jacobian import (
    conditioning,
    constraint_jacobians,
    forward_jacobian,
    forward_velocity,
    inverse_jacobian,
    inverse_velocity,
    singularity,
)
from .model.design import Design
from .model.legs import ACTUATOR_NAMES
from .model.pose import quaternion, rotation_matrix

__all__ = [
    "ACTUATOR_NAMES",
    "Design",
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
    "quaternion",
    "reachability",
    "rotation_matrix",
    "singularity",
]
