"""A bounded, growable store of recorded samples (time, pose, actuators)."""

from __future__ import annotations

import numpy as np

from .ikd import sample_rows

#: Most samples one recording holds.
MAX_SAMPLES = 1_000_000


class Recording:
    """Samples (time s, pose, actuators) in the core's units (design unit and radians), at
    most ``capacity`` of them; :meth:`rows` converts them to ``.ikd`` file units.

    :meth:`add` refuses samples once the recording is full instead of dropping old ones.
    """

    def __init__(self, capacity: int = MAX_SAMPLES):
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        self._data = np.empty((min(capacity, 1024), 13))
        self._count = 0

    def __len__(self) -> int:
        return self._count

    @property
    def full(self) -> bool:
        """True when no further sample fits."""
        return self._count >= self.capacity

    @property
    def last_time(self) -> float | None:
        """Time of the last sample (s), None when empty."""
        return float(self._data[self._count - 1, 0]) if self._count else None

    def add(self, time: float, pose, actuators) -> bool:
        """Append one sample (pose and actuators in the core's units); False if full."""
        if self.full:
            return False
        if self._count == self._data.shape[0]:
            grown = np.empty((min(2 * self._count, self.capacity), 13))
            grown[: self._count] = self._data[: self._count]
            self._data = grown
        row = self._data[self._count]
        row[0] = time
        row[1:7] = pose
        row[7:13] = actuators
        self._count += 1
        return True

    @property
    def times(self) -> np.ndarray:
        """Sample times (M,), s (a copy)."""
        return self._data[: self._count, 0].copy()

    @property
    def poses(self) -> np.ndarray:
        """Poses (M, 6) in the design unit and radians (a copy)."""
        return self._data[: self._count, 1:7].copy()

    def rows(self) -> np.ndarray:
        """The samples as ``.ikd`` rows (M, 13) in file units (degrees)."""
        d = self._data[: self._count]
        return sample_rows(d[:, 0], d[:, 1:7], d[:, 7:13])

    def clear(self) -> None:
        """Remove every sample."""
        self._data = np.empty((min(self.capacity, 1024), 13))
        self._count = 0
