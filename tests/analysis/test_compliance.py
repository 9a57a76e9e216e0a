"""Principal stiffnesses, ellipsoids and the objective against inverses of K, singular
poses of each class against the kinematics, and the design-study columns."""

import math

import numpy as np
import pytest
from stiffness_routes import (
    SOFT,
    STIFF,
    TOOL,
    WEIGHT,
    locked_motion_order,
    si_pose,
    si_twin,
    spring_constants,
)
from support import DEFAULT, IMIDAS, first_kind_pose, random_poses

from hybridpm import constraint_jacobians, forward_jacobian
from hybridpm.analysis.compliance import (
    compliance,
    compliance_from,
    min_stiffness,
    singular_directions,
    weakest_stiffness,
)
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.stiffness import stiffness_matrix
from hybridpm.analysis.study import study_design
from hybridpm.analysis.workspace import constant_orientation_workspace

# -- singular poses ------------------------------------------------------------------------


def test_first_kind_singularity_has_infinite_compliance_along_the_locked_motion():
    pose = first_kind_pose()
    sd = singular_directions(DEFAULT, pose)
    assert sd.kind == "first kind" and sd.rigid == {}
    z = sd.compliant
    assert locked_motion_order(DEFAULT, pose, z) == pytest.approx(2.0, abs=0.05)
    K = stiffness_matrix(DEFAULT, pose, STIFF)
    assert np.linalg.norm(K @ z) < 1e-9 * np.abs(K).max()
    c = compliance(DEFAULT, pose, STIFF)
    for part, values, vectors in (
        (z[:3], c.translational_stiffness, c.translational_directions),
        (z[3:], c.rotational_stiffness, c.rotational_directions),
    ):
        assert abs(values[0]) < 1e-12 * values[2] and c.translational_axes[0] > 1e9 / values[2]
        assert abs(vectors[:, 0] @ part) == pytest.approx(np.linalg.norm(part), rel=1e-6)
    # Approaching it, the compliance grows like the inverse square of the distance.
    weakest = [
        compliance(DEFAULT, pose + [0, 0, 0, 0, 0, e], STIFF).min_translational
        for e in (1e-3, 5e-4)
    ]
    assert weakest[0] / weakest[1] == pytest.approx(4.0, rel=0.01)


def test_second_kind_singularity_is_infinitely_stiff_along_the_motor_legs_normal():
    # Roll -30 deg at z = 500 puts anchor 1 on motor 1's radial axis (the y axis).
    pose = np.array([0.0, 400.0, 500.0, math.radians(-30.0), 0.0, 0.0])
    sd = singular_directions(DEFAULT, pose)
    assert sd.kind == "second kind" and sd.compliant is None and list(sd.rigid) == [0]
    n = sd.rigid[0]
    assert abs(n[1]) < 1e-12  # normal to the leg, which lies along y
    assert np.isnan(compliance(DEFAULT, pose, STIFF).min_translational)
    # The forward Jacobian stays finite: the compliance J diag(1/k) J^T is zero along the
    # wrench (n, r x n) that the leg transmits with no motor torque.
    J = forward_jacobian(si_twin(DEFAULT), si_pose(pose))
    C = J @ np.diag(1 / spring_constants(DEFAULT, pose, STIFF)) @ J.T
    wrench = constraint_jacobians(si_twin(DEFAULT), si_pose(pose))[0][0]
    assert np.linalg.norm(C @ wrench) < 1e-9 * np.linalg.norm(C) * np.linalg.norm(wrench)
    # Approaching it, K grows like 1 / rho^2 along that wrench, rho the anchor's distance
    # from the axis (which grows linearly with the roll offset).
    grow = []
    for e in (1e-3, 5e-4):
        near = pose + [0, 0, 0, e, 0, 0]
        wr = constraint_jacobians(si_twin(DEFAULT), si_pose(near))[0][0]
        C = np.linalg.inv(stiffness_matrix(DEFAULT, near, STIFF))
        grow.append(1.0 / (wr @ C @ wr))
    assert grow[1] / grow[0] == pytest.approx(4.0, rel=0.01)


def test_combined_singularity_has_infinite_compliance_sideways():
    # Flat platform in the base plane, shifted along y: every leg along y, leg 1 on its axis.
    pose = np.array([0.0, 300.0, 0.0, 0.0, 0.0, 0.0])
    sd = singular_directions(DEFAULT, pose)
    assert sd.kind == "combined" and list(sd.rigid) == [0]
    np.testing.assert_allclose(np.abs(sd.compliant), [1, 0, 0, 0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(np.abs(sd.rigid[0]), [0, 0, 1], atol=1e-12)
    assert locked_motion_order(DEFAULT, pose, sd.compliant) == pytest.approx(2.0, abs=0.05)


# -- principal stiffnesses and the objective -----------------------------------------------


def test_principal_stiffnesses_are_the_compliance_ellipsoids_of_unit_loads():
    for load in (None, TOOL + WEIGHT, TOOL + PlatformLoad(couple=(400.0, 0.0, -900.0))):
        for pose in random_poses(DEFAULT, 2, seed=17):
            K = stiffness_matrix(DEFAULT, pose, SOFT, load)
            C = np.linalg.inv(K)
            c = compliance(DEFAULT, pose, SOFT, load)
            for block, axes, dirs in (
                (C[:3, :3], c.translational_axes, c.translational_directions),
                (C[3:, 3:], c.rotational_axes, c.rotational_directions),
            ):
                # The deflections under unit loads of every direction: an ellipsoid.
                np.testing.assert_allclose(np.linalg.svd(block, compute_uv=False), axes, rtol=1e-8)
                for i in range(3):
                    along = block @ np.linalg.svd(block)[0][:, i]
                    assert abs(dirs[:, i] @ along) == pytest.approx(np.linalg.norm(along), rel=1e-6)
            np.testing.assert_allclose(c.translational_stiffness, 1 / c.translational_axes)


def test_min_stiffness_objective_matches_the_compliance():
    poses = random_poses(IMIDAS, 50, seed=18)
    t, r = min_stiffness(IMIDAS, poses, 4e8, [1e8, 2e8, 1.5e8])
    c = compliance(IMIDAS, poses, ActuatorStiffness(motor=4e8, piston=[1e8, 2e8, 1.5e8]))
    np.testing.assert_allclose(t, c.min_translational, rtol=1e-9)
    np.testing.assert_allclose(r, c.min_rotational, rtol=1e-9)
    one = min_stiffness(IMIDAS, poses[3], 4e8, [1e8, 2e8, 1.5e8])
    assert np.shape(one[0]) == () and one[0] == pytest.approx(t[3])
    # Untilted, the Stewart counterpart gives way sideways; a load there has no unique
    # preload, so its loaded stiffness is undefined.
    untilted = DEFAULT.reset_pose + np.array([[0, 0, 0, 0, 0, 0], [100, 0, 300, 0, 0, 0]])
    assert np.all(np.abs(weakest_stiffness(DEFAULT, untilted, STIFF, stewart=True)[0]) < 1e-6)
    assert np.isnan(weakest_stiffness(DEFAULT, untilted, STIFF, WEIGHT, stewart=True)[0]).all()


def test_compliance_from_tests_symmetry_itself():
    pose = random_poses(DEFAULT, 1, seed=19)[0]
    load = TOOL + PlatformLoad(couple=(0.0, 600.0, 0.0))
    K = stiffness_matrix(DEFAULT, pose, SOFT, load)
    given = compliance(DEFAULT, pose, SOFT, load)
    found = compliance_from(K, 1.5)
    np.testing.assert_allclose(found.rotational_axes, given.rotational_axes, rtol=1e-12)


def test_design_study_columns_hold_the_weakest_stiffnesses():
    row = study_design(DEFAULT, resolution=6, motor_stiffness=4e8, piston_stiffness=1e8)
    c = compliance(DEFAULT, DEFAULT.reset_pose, STIFF)
    assert row["translational_stiffness_reset"] == pytest.approx(float(c.min_translational))
    assert row["rotational_stiffness_reset"] == pytest.approx(float(c.min_rotational))
    ws = constant_orientation_workspace(DEFAULT, resolution=6)
    t, r = min_stiffness(DEFAULT, ws.poses(), 4e8, 1e8)
    assert row["translational_stiffness_min"] == pytest.approx(t.min())
    assert row["rotational_stiffness_min"] == pytest.approx(r.min())
    assert row["translational_stiffness_min"] <= row["translational_stiffness_reset"]
