"""Statics and dynamics in SI units (thesis chapter 5).

- :mod:`.massprops`: mass properties of the moving parts; :mod:`.legbodies`: leg-body motion.
- :mod:`.statics`: reduced efforts tau = J^T w, holding efforts.
- :mod:`.motion`: the SI kinematics of platform states and the actuator rates.
- :mod:`.newton_euler`, :mod:`.lagrange`: the two formulations of the inverse dynamics.
- :mod:`.inverse`: :func:`inverse_dynamics` along a trajectory, kinetic energy.
- :mod:`.actuator_limits`: efforts and speeds against actuator ratings.
- :mod:`.mjcf`, :mod:`.simulate` (with :mod:`.mjcf_writer`, :mod:`.simresult`): the design's
  MuJoCo model and closed-loop simulation; import them directly, since they load MuJoCo,
  which takes most of a second.
"""

from .inverse import METHODS, DynamicsResult, inverse_dynamics, kinetic_energy
from .lagrange import lagrange_euler, mass_matrix
from .massprops import MassProperties
from .motion import actuator_motion
from .newton_euler import newton_euler
from .statics import holding_efforts, load_wrench, reduced_efforts

__all__ = [
    "METHODS",
    "DynamicsResult",
    "MassProperties",
    "actuator_motion",
    "holding_efforts",
    "inverse_dynamics",
    "kinetic_energy",
    "lagrange_euler",
    "load_wrench",
    "mass_matrix",
    "newton_euler",
    "reduced_efforts",
]
