"""Where the app's 3D scene draws the mechanism's parts, read back from its nodes' values
(design unit, world frame)."""

from __future__ import annotations

import numpy as np
from viser.transforms import SO3

from app.views.scene import RODS


def rod_ends(legs) -> np.ndarray:
    """The far ends (6, 3) of the legs' rods: each unit rod runs along its instance's z axis
    for its z scale."""
    length = np.asarray(legs.batched_scales)[RODS, 2]
    along = np.stack([np.zeros(6), np.zeros(6), length], axis=1)
    return legs.batched_positions[RODS] + SO3(np.asarray(legs.batched_wxyzs[RODS])).apply(along)


def ball_centres(mechanism) -> np.ndarray:
    """The centres (6, 3) of the balls, placed in the platform frame."""
    platform = mechanism.platform
    return (
        SO3(np.asarray(platform.wxyz)).apply(mechanism.balls.batched_positions) + platform.position
    )
