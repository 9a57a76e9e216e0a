"""The stiffness matrix against independent routes: finite differences of the closed-form
IK and of the total potential, the wrench balance by virtual work, the Stewart Jacobian,
closed forms at the reset pose, and the same case in three units."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from stiffness_routes import (
    MM,
    SOFT,
    STIFF,
    TOOL,
    WEIGHT,
    central_hessian,
    central_jacobian,
    coordinates,
    displaced,
    load_potential,
    load_wrench,
    rel,
    rest_readings,
    si_pose,
    si_twin,
    spring_constants,
    total_potential,
    wrapped,
)
from support import DEFAULT, IMIDAS, perturbed, random_poses, reachable_poses

from hybridpm import Design, leg_joints
from hybridpm.analysis.accuracy import error_ellipsoid, stewart_inverse_jacobian
from hybridpm.analysis.compliance import (
    compliance,
)
from hybridpm.analysis.deflection import deflection
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.stiffness import equal_motor_stiffness, stiffness_matrix
from hybridpm.dynamics import MassProperties

# -- unloaded ------------------------------------------------------------------------------


@settings(max_examples=25, deadline=None)
@given(reachable_poses())
def test_unloaded_stiffness_is_jt_k_j_of_the_closed_form_ik(pose):
    J = central_jacobian(lambda x: coordinates(DEFAULT, displaced(pose, x)))
    K = stiffness_matrix(DEFAULT, pose, STIFF)
    k = spring_constants(DEFAULT, pose, STIFF)
    assert rel(K, J.T @ (k[:, None] * J)) < 1e-6
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-9 * np.abs(K).max())
    assert np.linalg.eigvalsh(K)[0] > 0


@pytest.mark.parametrize("design", [IMIDAS, perturbed(DEFAULT, 1), perturbed(IMIDAS, 2)])
def test_unloaded_stiffness_on_other_and_perturbed_machines(design):
    rods = ActuatorStiffness.from_rod(motor=3e8, young_modulus=2.1e11, area=1.2e-3)
    for pose in random_poses(design, 3, seed=4):
        J = central_jacobian(lambda x, p=pose: coordinates(design, displaced(p, x)))
        for actuators in (STIFF, rods):
            k = spring_constants(design, pose, actuators)
            assert rel(stiffness_matrix(design, pose, actuators), J.T @ (k[:, None] * J)) < 1e-6


def test_compliance_is_the_error_covariance_with_sigma_squared_one_over_k():
    # C = J diag(1/k) J^T: the accuracy module's covariance for sigma_i = 1/sqrt(k_i).
    for pose in random_poses(DEFAULT, 3, seed=8):
        C = np.linalg.inv(stiffness_matrix(DEFAULT, pose, STIFF))
        cov = error_ellipsoid(DEFAULT, pose, 1 / math.sqrt(4e8), 1 / math.sqrt(1e8) / MM).covariance
        scale = np.array([MM] * 3 + [1.0] * 3)
        assert rel(C, cov * np.outer(scale, scale)) < 1e-9


# -- loaded ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "design, stewart",
    [(DEFAULT, False), (IMIDAS, False), (perturbed(DEFAULT, 5), False), (DEFAULT, True)],
)
def test_loaded_stiffness_is_the_hessian_of_the_total_potential(design, stewart):
    load = TOOL + WEIGHT
    pose = random_poses(design, 1, seed=6)[0]
    if stewart:  # off the untilted poses, where the Stewart counterpart is singular
        pose = pose + np.array([0, 0, 0, 0.2, -0.15, 0.1])
    q0 = rest_readings(design, pose, SOFT, load, stewart)
    energy = total_potential(design, pose, SOFT, load, q0, stewart)
    gradient = central_jacobian(lambda x: energy(x)[:, None])[0]
    K = stiffness_matrix(design, pose, SOFT, load, stewart=stewart)
    K0 = stiffness_matrix(design, pose, SOFT, stewart=stewart)
    H = central_hessian(energy)
    # The pose is an equilibrium, the geometric term matters, and K is the Hessian.
    assert np.abs(gradient).max() < 1e-6 * np.abs(load.forces).max()
    assert rel(K, K0) > 1e-3
    assert rel(K, H) < 1e-6
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-12 * np.abs(K).max())


@settings(max_examples=15, deadline=None)
@given(reachable_poses(IMIDAS))
def test_geometric_term_is_the_hessian_of_the_tensions_times_the_coordinates(pose):
    # K - K0 = sum s_i d^2 q_i/dx^2 + d^2 U_load/dx^2 = Hessian of s . q(x) + U_load(x).
    load = TOOL + WEIGHT
    dqdx = central_jacobian(lambda x: coordinates(IMIDAS, displaced(pose, x)))
    s = np.linalg.solve(dqdx.T, load_wrench(load, pose))
    q_ref = coordinates(IMIDAS, pose[None])

    def work(x):
        poses = displaced(pose, x, MM)
        return (wrapped(coordinates(IMIDAS, poses) - q_ref) @ s) + load_potential(load, poses)

    H = central_hessian(work, np.full(6, 1e-4))
    geometric = stiffness_matrix(IMIDAS, pose, STIFF, load) - stiffness_matrix(IMIDAS, pose, STIFF)
    assert rel(geometric, H) < 1e-5


def test_compressed_legs_soften_and_hanging_legs_stiffen_the_platform_sideways():
    # Reset pose: all legs vertical, the pistons carry the weight W/3 each and the motors
    # nothing, so the sideways block changes by -W/h (an inverted pendulum) or +W/h hanging.
    h = DEFAULT.stroke * MM
    for g, sign in ((-9.81, -1.0), (9.81, 1.0)):
        mass = MassProperties.uniform(200.0, 1.5, gravity=(0, 0, g))
        K = stiffness_matrix(DEFAULT, DEFAULT.reset_pose, STIFF, PlatformLoad.weight(mass))
        K0 = stiffness_matrix(DEFAULT, DEFAULT.reset_pose, STIFF)
        np.testing.assert_allclose((K - K0)[:2, :2], sign * 200 * 9.81 / h * np.eye(2), atol=1e-6)
        assert np.abs((K - K0)[2, :3]).max() < 1e-6


def _wrench_on_platform(design, pose, actuators, load, q0, x):
    """Total wrench (force, moment about the platform origin) at pose ⊕ x: the springs' by
    virtual work (central differences of their energy along twists there) plus the load."""
    k = spring_constants(design, pose, actuators)
    here = displaced(pose, x)[0]

    def energy(y):
        return 0.5 * (k * wrapped(coordinates(design, displaced(here, y)) - q0) ** 2).sum(axis=1)

    springs = -central_jacobian(lambda y: energy(y)[:, None], np.full(6, 1e-7))[0]
    return springs + load_wrench(load, here)


@pytest.mark.parametrize("couple", [(0.0, 0.0, 0.0), (300.0, -500.0, 800.0)])
def test_stiffness_is_minus_the_rate_of_the_total_wrench(couple):
    # K = -dW/dx at the equilibrium.  With a dead couple c (no potential) K is not
    # symmetric: K - K^T = -[c]x in the rotation block and zero elsewhere.
    load = TOOL + PlatformLoad(couple=couple)
    pose = random_poses(DEFAULT, 1, seed=9)[0]
    q0 = rest_readings(DEFAULT, pose, SOFT, load)
    assert np.abs(_wrench_on_platform(DEFAULT, pose, SOFT, load, q0, np.zeros(6))).max() < 1e-4
    numeric = -central_jacobian(
        lambda x: np.array([_wrench_on_platform(DEFAULT, pose, SOFT, load, q0, xi) for xi in x])
    )
    K = stiffness_matrix(DEFAULT, pose, SOFT, load)
    assert rel(K, numeric) < 1e-6
    cx, cy, cz = couple
    skew = np.zeros((6, 6))
    skew[3:, 3:] = -np.array([[0, -cz, cy], [cz, 0, -cx], [-cy, cx, 0]])
    np.testing.assert_allclose(K - K.T, skew, atol=1e-6 * np.abs(K).max())


# -- units -----------------------------------------------------------------------------------


def test_the_same_case_in_mm_cm_and_m_gives_the_same_si_results():
    rods = ActuatorStiffness.from_rod(motor=3e8, young_modulus=2.1e11, area=1.2e-3)
    pose_mm = random_poses(DEFAULT, 1, seed=15)[0]
    load = TOOL + WEIGHT + PlatformLoad(couple=(50.0, 0.0, 20.0))
    results = []
    for unit, factor in (("mm", 1.0), ("cm", 0.1), ("m", 1e-3)):
        design = Design(1000.0 * factor, 1500.0 * factor, 2000.0 * factor)
        pose = pose_mm * np.array([factor] * 3 + [1.0] * 3)
        K = stiffness_matrix(design, pose, rods, load, unit)
        c = compliance(design, pose, rods, None, unit)
        d = deflection(design, pose, rods, load, unit)
        results.append((K, c.translational_stiffness, c.rotational_stiffness, d.exact, d.linear))
    for other in results[1:]:
        for a, b in zip(results[0], other, strict=True):
            assert rel(b, a) < 1e-10


# -- Stewart counterpart and comparisons -------------------------------------------------------


def test_stewart_stiffness_is_jt_k_j_of_the_stewart_jacobian():
    for pose in random_poses(DEFAULT, 3, seed=16):
        J = stewart_inverse_jacobian(si_twin(DEFAULT), si_pose(pose))[[0, 2, 4, 1, 3, 5]]
        K = stiffness_matrix(DEFAULT, pose, STIFF, stewart=True)
        assert rel(K, 1e8 * J.T @ J) < 1e-12
    # Untilted, the congruent Stewart platform is singular: translations across the
    # (parallel) legs and the turn about them cost nothing.
    c = compliance(DEFAULT, DEFAULT.reset_pose, STIFF, stewart=True)
    assert (
        np.abs(c.translational_stiffness[:2]).max() < 1e-12 * c.translational_stiffness[2]
        and abs(c.rotational_stiffness[0]) < 1e-12 * c.rotational_stiffness[2]
    )
    assert abs(c.rotational_directions[2, 0]) == pytest.approx(1.0)


def test_equal_motor_stiffness_puts_the_anchor_stiffness_of_a_motor_leg_at_k_p():
    # In the thesis design at the reset pose the anchor lies at the stroke from the axis.
    assert equal_motor_stiffness(DEFAULT, 1e8) == pytest.approx(1e8 * 2.0**2, rel=1e-12)
    design = perturbed(DEFAULT, 7, offsets=False)
    joints = leg_joints(design, design.reset_pose)[[0, 2, 4]]
    rho = joints[:, 2] * np.sin(joints[:, 1]) * MM
    assert equal_motor_stiffness(design, 1e8) == pytest.approx(1e8 * np.mean(rho**2), rel=1e-9)
