"""The mechanism's vocabulary: designs, their derived data, poses and units.

- :mod:`.legs`: leg numbering, branch angles, actuator names.
- :mod:`.design`: :class:`Design` (construction parameters) and :class:`LegGeometry`
  (a built machine's own leg geometry).
- :mod:`.derived`: :class:`DerivedData`, what is computed once per design.
- :mod:`.pose`: rotations, quaternions, Euler rates, anchors.
- :mod:`.units`: length units, SI conversion and the display units (degrees).
- :mod:`.vec3`: fast dot and cross products of 3-vectors.

The lowest layer: it imports no other part of hybridpm.
"""

from .derived import DerivedData
from .design import Design, LegGeometry

__all__ = ["DerivedData", "Design", "LegGeometry"]
