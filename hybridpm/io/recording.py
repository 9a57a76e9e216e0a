"""A bounded, growable store of ``.ikd`` sample rows."""

from __future__ import annotations

import numpy as np

from .ikd import sample_rows

#: Most samples one recording holds.
MAX_SAMPLES = 1_000_000


class Recording:
    """Samples (time, pose, actuators) in ``.ikd`` file units, at most ``capacity`` of them.

    :meth:`add` refuses samples once the recording is full instead of dropping old ones.
    """

    def __init__(self, capacity: int = MAX_SAMPLES):
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        self.capacity = capacity
        self._rows = np.empty((min(capacity, 1024), 13))
        self._count = 0

    def __len__(self) -> int:
        return self._count

    @property
    def full(self) -> bool:
        """True when no further sample fits."""
        return self._count >= self.capacity

    def add(self, time: float, pose, actuators) -> bool:
        """Append one sample (pose and actuators in radians and mm); False if full."""
        if self.full:
            return False
        if self._count == self._rows.shape[0]:
            grown = np.empty((min(2 * self._count, self.capacity), 13))
            grown[: self._count] = self._rows[: self._count]
            self._rows = grown
        self._rows[self._count] = sample_rows([time], [pose], [actuators])[0]
        self._count += 1
        return True

    def rows(self) -> np.ndarray:
        """A copy of the samples, shape (M, 13)."""
        return self._rows[: self._count].copy()

    def clear(self) -> None:
        """Remove every sample."""
        self._rows = np.empty((min(self.capacity, 1024), 13))
        self._count = 0
