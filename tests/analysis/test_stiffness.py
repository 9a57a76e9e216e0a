"""Stiffness against independent routes: finite differences of the closed-form IK and of the
total potential, the wrench balance by finite differences, scipy root finding, the Stewart
and forward Jacobians of the kinematics, closed forms at the reset pose."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from scipy.optimize import root
from scipy.spatial.transform import Rotation
from support import DEFAULT, IMIDAS, first_kind_pose, perturbed, random_poses, reachable_poses

from hybridpm import Design, constraint_jacobians, forward_jacobian, inverse_kinematics, leg_joints
from hybridpm.analysis.accuracy import error_ellipsoid, stewart_inverse_jacobian
from hybridpm.analysis.compliance import (
    compliance,
    compliance_from,
    min_stiffness,
    singular_directions,
    weakest_stiffness,
)
from hybridpm.analysis.deflection import deflection
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.reachable import reachable_grid
from hybridpm.analysis.stiffness import equal_motor_stiffness, stiffness_matrix
from hybridpm.analysis.stiffness_views import (
    MAX_MAP_NODES,
    plane_axes,
    stiffness_map,
    stiffness_readout,
)
from hybridpm.analysis.study import study_design
from hybridpm.analysis.workspace import constant_orientation_workspace
from hybridpm.dynamics import MassProperties
from hybridpm.dynamics.statics import gravity_wrench
from hybridpm.dynamics.statics import load_wrench as statics_load_wrench
from hybridpm.model.pose import euler_from_matrix, rotation_matrix

MM = 1e-3
STIFF = ActuatorStiffness(motor=4e8, piston=1e8)
# Soft actuators: under the loads below the geometric term is a few per cent of K.
SOFT = ActuatorStiffness(motor=[8e5, 6e5, 7e5], piston=[2e5, 3e5, 2.5e5])
TOOL = PlatformLoad.force([400.0, -300.0, -2500.0], [0.25, -0.1, 0.3])
WEIGHT = PlatformLoad.weight(
    MassProperties.uniform(150.0, 1.5, payload=50.0, payload_com=[0.2, 0, 0.1])
)
STEPS = np.array([1e-5] * 6)  # m and rad


# -- independent routes ---------------------------------------------------------------------


def displaced(pose, x, unit=MM):
    """Poses (M, 6) reached from ``pose`` (design unit) by displacements x = (dp m, dphi
    rad) (M, 6): t + dp and exp([dphi]) R (scipy's rotation vector)."""
    x = np.atleast_2d(x)
    R = Rotation.from_rotvec(x[:, 3:]).as_matrix() @ rotation_matrix(pose)
    return np.concatenate([pose[:3] + x[:, :3] / unit, euler_from_matrix(R)], axis=1)


def coordinates(design, poses, unit=MM, stewart=False):
    """Actuator readings (M, 6) in rad and m: the closed-form IK, or the leg lengths."""
    if stewart:
        legs = leg_joints(design, poses)[..., 2][:, [0, 2, 4, 1, 3, 5]]
        return legs * unit
    q = inverse_kinematics(design, poses).copy()
    q[:, 3:] *= unit
    return q


def wrapped(dq):
    out = dq.copy()
    out[:, :3] = (out[:, :3] + np.pi) % (2 * np.pi) - np.pi
    return out


def load_potential(load, poses, unit=MM):
    """-sum f . (t + R p) (M,), J."""
    R = rotation_matrix(poses)
    points = poses[:, None, :3] * unit + np.einsum("nij,mj->nmi", R, load.points)
    return -np.einsum("nmi,mi->n", points, load.forces)


def central_jacobian(fun, h=STEPS):
    """d fun / dx at x = 0 by central differences, fun: (M, 6) -> (M, k)."""
    e = np.diag(h)
    cols = (fun(e) - fun(-e)) / (2 * h[:, None])
    return cols.T


def central_hessian(fun, h=STEPS):
    """Hessian of fun: (M, 6) -> (M,) at x = 0 by central differences."""
    e = np.diag(h)
    i, j = np.meshgrid(range(6), range(6), indexing="ij")
    corners = [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    x = np.concatenate([a * e[i.ravel()] + b * e[j.ravel()] for a, b in corners])
    f = fun(x).reshape(4, 36)
    return ((f[0] - f[1] - f[2] + f[3]) / (4 * h[i.ravel()] * h[j.ravel()])).reshape(6, 6)


def spring_constants(design, pose, actuators, stewart=False):
    lengths = leg_joints(design, pose)[[0, 2, 4, 1, 3, 5], 2] * MM
    return actuators.values(lengths[None], stewart=stewart)[0]


def load_wrench(load, pose):
    """(force, moment about the platform origin) of the forces by virtual work, minus the
    gradient of their potential along (dp, dphi), plus the dead couple."""
    w = -central_jacobian(lambda x: load_potential(load, displaced(pose, x))[:, None])[0]
    return w + np.concatenate([np.zeros(3), load.couple])


def rest_readings(design, pose, actuators, load, stewart=False):
    """Readings q0 whose springs hold ``pose`` in equilibrium under ``load``: q(pose) - s / k
    with the tensions s from virtual work, s = J^T w (J the forward Jacobian by finite
    differences of the IK)."""
    q = coordinates(design, pose[None], stewart=stewart)[0]
    dqdx = central_jacobian(lambda x: coordinates(design, displaced(pose, x), stewart=stewart))
    s = np.linalg.solve(dqdx.T, load_wrench(load, pose))
    return q - s / spring_constants(design, pose, actuators, stewart)


def total_potential(design, pose, actuators, load, q0, stewart=False):
    k = spring_constants(design, pose, actuators, stewart)

    def energy(x):
        poses = displaced(pose, x)
        dq = wrapped(coordinates(design, poses, stewart=stewart) - q0)
        return 0.5 * (k * dq**2).sum(axis=1) + load_potential(load, poses)

    return energy


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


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


# -- singular poses ------------------------------------------------------------------------


def _locked_motion_order(design, pose, twist):
    """How the actuator readings change along ``twist``: the slope of log |dq| against
    log eps (2 when they are locked to first order).  Motor readings count modulo pi: a
    leg on its axis reads theta or theta + pi (the same plane) by the sign of rounding."""
    q = coordinates(design, pose[None])
    dq = []
    for e in (1e-4, 2e-4):
        change = coordinates(design, displaced(pose, e * twist)) - q
        change[:, :3] = (change[:, :3] + np.pi / 2) % np.pi - np.pi / 2
        dq.append(np.abs(change).max())
    return math.log(dq[1] / dq[0]) / math.log(2.0)


def test_first_kind_singularity_has_infinite_compliance_along_the_locked_motion():
    pose = first_kind_pose()
    sd = singular_directions(DEFAULT, pose)
    assert sd.kind == "first kind" and sd.rigid == {}
    z = sd.compliant
    assert _locked_motion_order(DEFAULT, pose, z) == pytest.approx(2.0, abs=0.05)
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
    assert _locked_motion_order(DEFAULT, pose, sd.compliant) == pytest.approx(2.0, abs=0.05)


def si_twin(design):
    return design.with_changes(
        inner_radius=design.inner_radius * MM,
        outer_radius=design.outer_radius * MM,
        stroke=design.stroke * MM,
    )


def si_pose(pose):
    return np.asarray(pose) * np.array([MM] * 3 + [1.0] * 3)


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


# -- bad input ---------------------------------------------------------------------------------


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="motor stiffness"):
        ActuatorStiffness(motor=-1.0, piston=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        ActuatorStiffness(motor=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        ActuatorStiffness(motor=1.0, piston=1.0, piston_rigidity=1.0)
    with pytest.raises(ValueError, match="piston"):
        ActuatorStiffness(motor=1.0, piston=[1.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="pair up"):
        PlatformLoad(forces=[[1, 2, 3]], points=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="couple"):
        PlatformLoad(couple=(1.0, 2.0))
    with pytest.raises(ValueError, match="conservative"):
        weakest_stiffness(DEFAULT, DEFAULT.reset_pose, STIFF, PlatformLoad(couple=(1, 0, 0)))
    with pytest.raises(ValueError, match="poses"):
        stiffness_matrix(DEFAULT, np.zeros(5), STIFF)
    with pytest.raises(ValueError, match="pose"):
        stiffness_readout(DEFAULT, np.zeros((2, 6)), STIFF)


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


def test_platform_loads_have_the_wrenches_of_the_statics_module():
    poses = random_poses(DEFAULT, 5, seed=21)
    R = rotation_matrix(poses)
    mass = MassProperties.uniform(120.0, 1.5, payload=30.0, payload_com=[0.1, -0.2, 0.3])
    np.testing.assert_allclose(PlatformLoad.weight(mass).wrench(R), gravity_wrench(mass, poses))
    force, point = np.array([10.0, -20.0, 30.0]), np.array([100.0, 50.0, 300.0])
    tool = PlatformLoad.force(force, point * MM) + PlatformLoad(couple=(1.0, 2.0, 3.0))
    expected = statics_load_wrench(poses, force, point, moment=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(tool.wrench(R), expected, atol=1e-12)
    assert PlatformLoad.weight(MassProperties()).is_zero and not tool.conservative
