"""The load the session's analyses assume: the mass properties entered in the Dynamics tab."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hybridpm.dynamics.massprops import MassProperties
from hybridpm.model.design import Design
from hybridpm.model.units import DEFAULT_LENGTH_UNIT, length_scale

_SCALE = length_scale(DEFAULT_LENGTH_UNIT)

#: The fields of :class:`MassInputs`: label (with unit) and hint.
LABELS = {
    "platform_mass": ("Platform mass (kg)", "a uniform triangular plate through the outer anchors"),
    "payload_mass": ("Payload (kg)", "a point mass fixed to the platform"),
    "payload_offset": ("Payload offset (mm)", "payload position in the platform frame"),
    "motor_inertia": (
        "Motor link inertia (kg m²)",
        "inertia of each rotating input link about its motor axis",
    ),
    "rod_mass": ("Piston rod mass (kg)", "mass of each translating input link"),
}


@dataclass(frozen=True)
class MassInputs:
    """The accepted mass-property inputs, in the app's units (kg, mm, kg m^2)."""

    platform_mass: float = 100.0
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    motor_inertia: float = 0.0
    rod_mass: float = 0.0

    def build(self, design: Design) -> MassProperties:
        """SI mass properties: a uniform triangular plate through the outer anchors of
        ``design`` and a point payload at ``payload_offset`` (mm, platform frame)."""
        return MassProperties.uniform(
            self.platform_mass,
            design.platform_outer * _SCALE,
            payload=self.payload_mass,
            payload_com=np.asarray(self.payload_offset, dtype=float) * _SCALE,
            motor_inertia=self.motor_inertia,
            rod_mass=self.rod_mass,
        )

    def changed(self, field: str, value, design: Design) -> MassInputs:
        """A copy with one field changed; ValueError (the core's message) if the mass
        properties it gives are not valid."""
        if field not in LABELS:
            raise ValueError(f"unknown mass input {field!r}")
        if isinstance(value, (tuple, list, np.ndarray)):
            value = tuple(float(v) for v in value)
        else:
            value = float(value)
        candidate = replace(self, **{field: value})
        candidate.build(design)
        return candidate
