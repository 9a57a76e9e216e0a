"""Deflections: the exact equilibrium against scipy's root finder on the potential's
gradient, the linear estimate's O(load^2) error, and the response to an extra load."""

import numpy as np
import pytest
from scipy.optimize import root
from scipy.spatial.transform import Rotation
from stiffness_routes import (
    MM,
    SOFT,
    STEPS,
    TOOL,
    WEIGHT,
    coordinates,
    rel,
    total_potential,
)
from support import DEFAULT, IMIDAS, first_kind_pose, perturbed, random_poses

from hybridpm.analysis.deflection import deflection
from hybridpm.analysis.elastic import PlatformLoad
from hybridpm.analysis.stiffness import stiffness_matrix
from hybridpm.model.pose import rotation_matrix


def test_extra_dead_load_moves_the_equilibrium_by_the_inverse_stiffness():
    load = TOOL + PlatformLoad(couple=(200.0, 100.0, -300.0))
    pose = random_poses(DEFAULT, 1, seed=10)[0]
    base = deflection(DEFAULT, pose, SOFT, load)
    extra = np.array([30.0, -20.0, 10.0, 5.0, 8.0, -6.0])  # N at the origin, N m dead couple
    moved = [
        deflection(
            DEFAULT,
            pose,
            SOFT,
            load + PlatformLoad.force(e * extra[:3]) + PlatformLoad(couple=e * extra[3:]),
        )
        for e in (1.0, -1.0)
    ]
    # Displacements relative to the loaded equilibrium, as (dp, rotation vector).
    R0 = rotation_matrix(base.equilibrium)
    rates = []
    for m in moved:
        turn = Rotation.from_matrix(rotation_matrix(m.equilibrium) @ R0.T).as_rotvec()
        rates.append(np.concatenate([(m.equilibrium[:3] - base.equilibrium[:3]) * MM, turn]))
    numeric = (rates[0] - rates[1]) / 2
    assert rel(numeric, np.linalg.solve(base.stiffness, extra)) < 1e-6


# -- deflection ------------------------------------------------------------------------------


@pytest.mark.parametrize("design", [DEFAULT, perturbed(IMIDAS, 3)])
def test_exact_deflection_is_where_the_potential_is_stationary(design):
    load = TOOL + WEIGHT
    poses = random_poses(design, 2, seed=12)
    result = deflection(design, poses, SOFT, load)
    assert result.converged.all()
    for pose, exact in zip(poses, result.exact, strict=True):
        q0 = coordinates(design, pose[None])[0]
        energy = total_potential(design, pose, SOFT, load, q0)

        def gradient(x, energy=energy):
            # The potential's gradient in the chart x -> pose (+) x, by central differences.
            e = np.diag(STEPS)
            return (energy(x + e) - energy(x - e)) / (2 * STEPS)

        found = root(gradient, np.zeros(6), tol=1e-10)
        assert found.success
        assert np.abs(exact - found.x).max() < 1e-7 * np.abs(found.x).max()


def test_linear_and_exact_deflections_differ_by_the_load_squared():
    pose = random_poses(DEFAULT, 1, seed=13)[0]
    scales = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
    gaps, sizes = [], []
    for a in scales:
        d = deflection(DEFAULT, pose, SOFT, (TOOL + WEIGHT).scaled(a))
        gaps.append(np.linalg.norm(d.difference))
        sizes.append(np.linalg.norm(d.exact))
    slope = np.polyfit(np.log(scales), np.log(gaps), 1)[0]
    assert 1.95 < slope < 2.05
    assert gaps[0] / sizes[0] < 1e-2


def test_deflection_batches_and_reports_the_loaded_stiffness():
    load = TOOL + WEIGHT
    poses = random_poses(DEFAULT, 4, seed=14)
    batch = deflection(DEFAULT, poses, SOFT, load)
    for i, pose in enumerate(poses):
        one = deflection(DEFAULT, pose, SOFT, load)
        np.testing.assert_allclose(one.exact, batch.exact[i], rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(one.equilibrium, batch.equilibrium[i], rtol=1e-12)
        # Its stiffness is that of the loaded equilibrium.
        at = stiffness_matrix(DEFAULT, one.equilibrium, SOFT, load)
        assert rel(one.stiffness, at) < 1e-6
    linear = np.linalg.solve(
        stiffness_matrix(DEFAULT, poses, SOFT), load.wrench(rotation_matrix(poses))[..., None]
    )[..., 0]
    np.testing.assert_allclose(batch.linear, linear, rtol=1e-10)


def test_a_load_on_a_first_kind_singular_pose_gives_no_deflection():
    # The linear estimate is infinite there, and Newton has nowhere to start.
    d = deflection(DEFAULT, first_kind_pose(), SOFT, TOOL)
    assert not d.converged and np.isnan(d.exact).all() and np.isnan(d.equilibrium).all()
