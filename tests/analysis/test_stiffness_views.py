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
from support import DEFAULT, first_kind_pose, perturbed, random_poses

from hybridpm import constraint_jacobians, inverse_kinematics
from hybridpm.analysis.compliance import (
    compliance,
)
from hybridpm.analysis.deflection import deflection
from hybridpm.analysis.elastic import ActuatorStiffness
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


def _same_readout(a, b):
    # At a first-kind pose the weakest stiffness is at the rounding level of the strongest.
    for part in ("translational", "rotational"):
        got, want = (getattr(r.compliance, f"{part}_stiffness") for r in (a, b))
        largest = np.nanmax(want, initial=0.0)
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12 * largest)
        assert getattr(a, f"min_{part}") == pytest.approx(got[0], nan_ok=True)
        # The directions through the matrix they diagonalise (equal stiffnesses share them).
        got, want = (
            getattr(r.compliance, f"{part}_directions")
            * getattr(r.compliance, f"{part}_stiffness")
            @ getattr(r.compliance, f"{part}_directions").T
            for r in (a, b)
        )
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9 * largest)
    # K itself is infinite at a second-kind pose (its figures rounding noise; NaN above).
    if np.isfinite(b.min_translational):
        scale = np.abs(b.stiffness).max()
        np.testing.assert_allclose(a.stiffness, b.stiffness, rtol=1e-9, atol=1e-9 * scale)
    for field in ("deflection", "deflection_linear"):
        np.testing.assert_allclose(getattr(a, field), getattr(b, field), rtol=1e-8, atol=1e-15)


def test_readout_from_the_jacobians_at_hand_is_the_readout_from_the_pose():
    # The app's pose state carries J_x, J_q and the readings: the readout from them must be
    # the one that computes the legs itself, on a perturbed machine with offsets too.
    rod = ActuatorStiffness.from_rod(motor=[3e6, 5e6, 4e6], young_modulus=2.1e11, area=1e-3)
    for design in (DEFAULT, perturbed(DEFAULT, 4)):
        for pose in random_poses(design, 3, seed=21):
            jacobians = constraint_jacobians(design, pose)
            readings = inverse_kinematics(design, pose)
            for actuators in (SOFT, rod):
                for load in (None, TOOL + WEIGHT):
                    _same_readout(
                        stiffness_readout(
                            design, pose, actuators, load, jacobians=jacobians, readings=readings
                        ),
                        stiffness_readout(design, pose, actuators, load),
                    )
    # Singular poses: NaN or zero where the recomputing readout has them.
    second = np.array([0.0, 400.0, 500.0, math.radians(-30.0), 0.0, 0.0])
    for pose, load in ((first_kind_pose(), None), (first_kind_pose(), TOOL), (second, None)):
        at_hand = stiffness_readout(
            DEFAULT, pose, STIFF, load, jacobians=constraint_jacobians(DEFAULT, pose)
        )
        _same_readout(at_hand, stiffness_readout(DEFAULT, pose, STIFF, load))
    with pytest.raises(ValueError, match="Stewart"):
        stiffness_readout(DEFAULT, second, STIFF, jacobians=jacobians, stewart=True)
