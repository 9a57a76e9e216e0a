"""The actuator elasticity the session's stiffness analyses assume, and the live readout.

The readout of a pose (:func:`readout_of`) takes what the pose state already holds (J_x,
J_q and the actuator readings) and the load of the Dynamics tab: the weight of the
platform and payload (:meth:`hybridpm.analysis.elastic.PlatformLoad.weight`), which the
session keeps with its mass properties.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from hybridpm.analysis.elastic import (
    DEFAULT_MOTOR_STIFFNESS,
    DEFAULT_PISTON_STIFFNESS,
    ActuatorStiffness,
    PlatformLoad,
)
from hybridpm.analysis.stiffness_views import StiffnessReadout, stiffness_readout

from .pose import PoseState

#: The fields of :class:`StiffnessInputs`: label, unit and hint.
LABELS = {
    "motor": (
        "Motor stiffness",
        "N m/rad",
        "torsional stiffness k_theta of each motor with its gearbox",
    ),
    "piston": ("Piston stiffness", "N/m", "axial stiffness k_p of each piston"),
}


@dataclass(frozen=True)
class StiffnessInputs:
    """The accepted actuator stiffnesses: motors (N m/rad) and pistons (N/m)."""

    motor: float = DEFAULT_MOTOR_STIFFNESS
    piston: float = DEFAULT_PISTON_STIFFNESS

    @cached_property
    def actuators(self) -> ActuatorStiffness:
        return ActuatorStiffness(motor=self.motor, piston=self.piston)

    def changed(self, field: str, value) -> StiffnessInputs:
        """A copy with one field changed; ValueError naming the field unless the value is
        a finite number > 0."""
        if field not in LABELS:
            raise ValueError(f"unknown stiffness input {field!r}")
        label, unit, _ = LABELS[field]
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{label} must be a number ({unit}), got {value!r}") from None
        if not (math.isfinite(number) and number > 0):
            raise ValueError(f"{label} must be a finite number > 0 {unit}, got {number:g}")
        return replace(self, **{field: number})


def readout_of(ps: PoseState, load: PlatformLoad, inputs: StiffnessInputs) -> StiffnessReadout:
    """The stiffness readout of a pose state under ``load``."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        return stiffness_readout(
            ps.design,
            ps.pose,
            inputs.actuators,
            load,
            jacobians=(ps.jx, ps.jq),
            readings=ps.actuators,
        )
