"""The live readout and the stiffness map against the core functions they summarise."""

import math

import numpy as np
import pytest
from stiffness_routes import (
    SOFT,
    STIFF,
    TOOL,
    WEIGHT,
)
from support import DEFAULT, random_poses

from hybridpm.analysis.compliance import (
    compliance,
)
from hybridpm.analysis.deflection import deflection
from hybridpm.analysis.reachable import reachable_grid
from hybridpm.analysis.stiffness_views import (
    MAX_MAP_NODES,
    plane_axes,
    stiffness_map,
    stiffness_readout,
)

# -- readout and map ---------------------------------------------------------------------------


def test_readout_is_the_loaded_compliance_and_deflection():
    pose = random_poses(DEFAULT, 1, seed=20)[0]
    load = TOOL + WEIGHT
    r = stiffness_readout(DEFAULT, pose, SOFT, load)
    d = deflection(DEFAULT, pose, SOFT, load)
    c = compliance(DEFAULT, d.equilibrium, SOFT, load)
    assert r.min_translational == pytest.approx(c.min_translational, rel=1e-6)
    assert r.min_rotational == pytest.approx(c.min_rotational, rel=1e-6)
    np.testing.assert_allclose(r.deflection, d.exact)
    np.testing.assert_allclose(r.deflection_linear, d.linear)
    free = stiffness_readout(DEFAULT, pose, SOFT)
    assert free.deflection.tolist() == [0.0] * 6
    assert free.min_translational == pytest.approx(
        float(compliance(DEFAULT, pose, SOFT).min_translational)
    )


def test_stiffness_map_of_a_plane_is_the_weakest_stiffness_inside_the_workspace():
    axes = plane_axes(DEFAULT, 2000.0, 12)
    m = stiffness_map(DEFAULT, STIFF, axes, (0.1, 0.0, 0.2))
    assert m.translational.shape == (12, 12, 1)
    inside = reachable_grid(DEFAULT, (0.1, 0.0, 0.2), axes)
    np.testing.assert_array_equal(m.reachable, inside)
    assert 0 < inside.sum() < inside.size
    assert np.isnan(m.translational[~inside]).all() and np.isfinite(m.rotational[inside]).all()
    i, j, _ = np.argwhere(inside)[len(np.argwhere(inside)) // 2]
    pose = np.array([axes[0][i], axes[1][j], 2000.0, 0.1, 0.0, 0.2])
    c = compliance(DEFAULT, pose, STIFF)
    assert m.translational[i, j, 0] == pytest.approx(float(c.min_translational), rel=1e-9)
    with pytest.raises(ValueError, match="at most"):
        big = int(math.isqrt(MAX_MAP_NODES)) + 1
        stiffness_map(DEFAULT, STIFF, (np.zeros(big), np.zeros(big), [0.0]))
