"""Design files: a :class:`~hybridpm.model.design.Design` as JSON, general geometry included.

The smallest file gives the radii and the stroke (millimetres, the design unit)::

    {"inner_radius": 1000, "outer_radius": 1500, "stroke": 2000}

Every other field is optional and, left out, takes the value of ``Design``:

- ``platform_inner_radius``, ``platform_outer_radius`` (mm);
- the limits ``piston_range``, ``leg_length_range`` (mm) and ``motor_range``,
  ``ujoint_range`` (radians) or ``motor_range_deg``, ``ujoint_range_deg`` (degrees), each a
  pair [min, max], and ``sphere_cone`` (radians) or ``sphere_cone_deg``;
- the built machine's geometry (:class:`~hybridpm.model.design.LegGeometry`), legs 1..6:
  ``base_points`` and ``platform_points`` (6 x 3, mm), ``joint_axes`` (6 x 3 directions of
  the first U-joint axes), ``actuator_offsets`` (motors 1-3 in radians, pistons 1-3 in mm;
  reading = geometric value + offset) or ``actuator_offsets_deg`` (the motors in degrees).

Files written here hold the radian forms, in the shortest decimal that reads back to the
same double, so a design round-trips exactly; the ``_deg`` forms are for files written by
hand.  An unknown field, a field given twice (radians and degrees) or a bad value is a
``ValueError`` that names the field.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import fields

import numpy as np

from ..model.design import Design, LegGeometry
from .textfile import read_parsed, write_text

FORMAT = "hybridpm design"
VERSION = 1
_REQUIRED = ("inner_radius", "outer_radius")
_SCALARS = ("stroke", "platform_inner_radius", "platform_outer_radius")
_LENGTH_PAIRS = ("piston_range", "leg_length_range")
#: Angle fields of the design (radians) that a file may also give in degrees (``NAME_deg``).
_ANGLES = ("motor_range", "ujoint_range", "sphere_cone")
_GEOMETRY = {"base_points": (6, 3), "platform_points": (6, 3), "joint_axes": (6, 3)}
_KNOWN = (
    {"format", "version", *_REQUIRED, *_SCALARS, *_LENGTH_PAIRS, *_GEOMETRY}
    | {*_ANGLES, *(f"{a}_deg" for a in _ANGLES)}
    | {"actuator_offsets", "actuator_offsets_deg"}
)


def _number(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return float(value)


def _array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    def flat(v, depth):
        if depth == len(shape):
            return [_number(name, v)]
        if not isinstance(v, list) or len(v) != shape[depth]:
            dims = " x ".join(map(str, shape))
            raise ValueError(f"{name} must be a list of {dims} numbers, got {value!r}")
        return [x for item in v for x in flat(item, depth + 1)]

    return np.array(flat(value, 0)).reshape(shape)


def _angle_field(data: dict, name: str, shape: tuple[int, ...]):
    """The radian value of ``name`` given in radians or as ``name_deg``, or None."""
    deg = f"{name}_deg"
    if name in data and deg in data:
        raise ValueError(f"give {name} or {deg}, not both")
    if name in data:
        return _array(name, data[name], shape)
    if deg in data:
        return np.radians(_array(deg, data[deg], shape))
    return None


def design_from_dict(data: dict) -> Design:
    """The Design of a parsed design file (see the module docstring)."""
    if not isinstance(data, dict):
        raise ValueError(f"a design file holds a JSON object, got {type(data).__name__}")
    unknown = sorted(set(data) - _KNOWN)
    if unknown:
        raise ValueError(f"unknown field {unknown[0]!r}; known fields: {', '.join(sorted(_KNOWN))}")
    if data.get("format", FORMAT) != FORMAT:
        raise ValueError(f"format must be {FORMAT!r}, got {data['format']!r}")
    if data.get("version", VERSION) != VERSION:
        raise ValueError(f"unsupported version {data['version']!r} (this reader knows {VERSION})")
    for name in _REQUIRED:
        if name not in data:
            raise ValueError(f"missing field {name!r}")
    kwargs = {name: _number(name, data[name]) for name in (*_REQUIRED, *_SCALARS) if name in data}
    for name in _LENGTH_PAIRS:
        if name in data:
            kwargs[name] = tuple(_array(name, data[name], (2,)))
    for name in _ANGLES:
        value = _angle_field(data, name, () if name == "sphere_cone" else (2,))
        if value is not None:
            kwargs[name] = float(value) if value.ndim == 0 else tuple(value)
    parts = {
        name: _array(name, data[name], shape) for name, shape in _GEOMETRY.items() if name in data
    }
    offsets = _offsets(data)
    if offsets is not None:
        parts["actuator_offsets"] = offsets
    if parts:
        kwargs["geometry"] = LegGeometry(**parts)
    return Design(**kwargs)


def _offsets(data: dict) -> np.ndarray | None:
    if "actuator_offsets" in data and "actuator_offsets_deg" in data:
        raise ValueError("give actuator_offsets or actuator_offsets_deg, not both")
    if "actuator_offsets" in data:
        return _array("actuator_offsets", data["actuator_offsets"], (6,))
    if "actuator_offsets_deg" in data:
        out = _array("actuator_offsets_deg", data["actuator_offsets_deg"], (6,))
        out[:3] = np.radians(out[:3])
        return out
    return None


def design_to_dict(design: Design) -> dict:
    """The fields of a design file for ``design``: the radii, the stroke, and every other
    field whose value differs from the one ``Design`` would take without it."""
    out: dict = {"format": FORMAT, "version": VERSION}
    out["inner_radius"] = design.inner_radius
    out["outer_radius"] = design.outer_radius
    out["stroke"] = design.stroke
    default = Design(design.inner_radius, design.outer_radius, design.stroke)
    for f in fields(Design):
        if f.name in ("inner_radius", "outer_radius", "stroke", "geometry"):
            continue
        value = getattr(design, f.name)
        if value != getattr(default, f.name):
            out[f.name] = list(value) if isinstance(value, tuple) else value
    if design.geometry is not None:
        out.update(design.geometry.as_dict())
    return out


def format_design(design: Design) -> str:
    """The JSON text of a design file (floats in their shortest exact form), one field a
    line and a 6 x 3 array one leg a line."""
    lines = []
    for key, value in design_to_dict(design).items():
        if isinstance(value, list) and value and isinstance(value[0], list):
            rows = ",\n".join("    " + json.dumps(row) for row in value)
            text = "[\n" + rows + "\n  ]"
        else:
            text = json.dumps(value)
        lines.append(f"  {json.dumps(key)}: {text}")
    return "{\n" + ",\n".join(lines) + "\n}\n"


def parse_design(text: str) -> Design:
    """The Design of the JSON text of a design file."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON: {exc}") from None
    return design_from_dict(data)


def read_design(path: str | os.PathLike) -> Design:
    """Read a design file; ``ValueError`` starting with the path for a bad one."""
    return read_parsed(path, parse_design)


def write_design(path: str | os.PathLike, design: Design) -> None:
    """Write ``design`` as a design file."""
    write_text(path, format_design(design))
