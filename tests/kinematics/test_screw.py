"""The thesis's screw formulation against the pose-based model and solver."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from support import DEFAULT, IMIDAS, random_poses, reachable_poses

from hybridpm import Design, forward_kinematics, inverse_kinematics, leg_joints
from hybridpm.kinematics.screw import (
    branch_points,
    branch_screws,
    distance_targets,
    recurrent_screw,
    screw_intersection,
    thesis_forward_kinematics,
    unit_screw,
)
from hybridpm.model.pose import platform_anchors, pose_distance


def _unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@settings(max_examples=50)
@given(st.floats(-3, 3), st.floats(-5, 5), st.integers(0, 2**32 - 1))
def test_recurrent_screw_keeps_the_dual_angle(alpha, a, seed):
    rng = np.random.default_rng(seed)
    ei = _unit_vectors(rng, 1)[0]
    ej = np.cross(ei, _unit_vectors(rng, 1)[0])
    ej /= np.linalg.norm(ej)
    point = rng.normal(size=3) * 3
    Ei, Ej = unit_screw(ei, point), unit_screw(ej, point)
    Ek = recurrent_screw(Ei, Ej, alpha, a)
    ek, mk = Ek[:3], Ek[3:]
    # Unit screw (2.11), perpendicular to and meeting E_j, dual angle alpha + w a with E_i (2.16).
    assert abs(ek @ ek - 1) < 1e-12 and abs(ek @ mk) < 1e-10
    assert abs(ek @ ej) < 1e-12
    assert abs(ek @ Ej[3:] + mk @ ej) < 1e-10
    assert abs(ek @ ei - np.cos(alpha)) < 1e-12
    assert abs(Ei[3:] @ ek + ei @ mk + a * np.sin(alpha)) < 1e-10


@given(reachable_poses())
@example(
    pose=np.array([ 6.94767257e-300, -4.03145524e+002,  1.40000000e+003,
            6.94767257e-300, -1.17549435e-038,  3.69163101e-001]),
).via('discovered failure')
def test_branch_screws_are_the_leg_model_of_eq_4_1(pose):
    a13, a24, a35 = leg_joints(DEFAULT, pose).T
    E = branch_screws(DEFAULT, a13, a24, a35)
    beta = np.radians([90, 90, 210, 210, 330, 330])
    c, s = np.cos(beta), np.sin(beta)
    S13, C13, S24, C24 = np.sin(a13), np.cos(a13), np.sin(a24), np.cos(a24)
    e4 = np.stack([s * C13 * S24 + c * C24, -c * C13 * S24 + s * C24, S13 * S24], axis=1)
    e5 = np.stack([c * S24 - s * C13 * C24, s * S24 + c * C13 * C24, -S13 * C24], axis=1)
    np.testing.assert_allclose(E[:, 3, :3], e4, atol=1e-12)
    np.testing.assert_allclose(E[:, 4, :3], e5, atol=1e-12)
    # E4 passes through the U-joint centre; E4 and E5 meet at the anchor (4.3).
    np.testing.assert_allclose(E[:, 3, 3:], np.cross(DEFAULT.base_points, e4), atol=1e-8)
    anchors = platform_anchors(DEFAULT.platform_points, pose)
    np.testing.assert_allclose(screw_intersection(E[:, 3], E[:, 4]), anchors, atol=1e-8)
    np.testing.assert_allclose(branch_points(DEFAULT, a13, a24, a35), anchors, atol=1e-8)


def test_distance_targets_are_eq_4_4():
    ra, rb = 1000.0, 1500.0
    expected = [rb - ra] * 3 + [np.sqrt(3) * ra] * 3 + [np.sqrt(3) * rb] * 3 + [np.sqrt(ra**2 + rb**2 + ra * rb)] * 3
    np.testing.assert_allclose(distance_targets(Design(ra, rb)), expected, rtol=1e-14)


def test_thesis_fk_agrees_with_newton_on_random_inputs():
    for design in (DEFAULT, IMIDAS):
        for pose in random_poses(design, 8, seed=21):
            act = inverse_kinematics(design, pose)
            thesis = thesis_forward_kinematics(design, act)
            newton = forward_kinematics(design, act, thesis.pose)
            assert thesis.success and newton.converged
            L = design.characteristic_length
            assert pose_distance(thesis.pose, newton.pose, L) <= 1e-6 * L
            assert pose_distance(newton.pose, pose, L) <= 1e-9 * L


def test_thesis_fk_on_the_appendix_c_input():
    d = Design(1.0, 1.5, 1.0)
    act = np.array([np.radians(105), np.radians(87), np.radians(112.61986495), 1.42929552, 1.0, 1.42929552])
    thesis = thesis_forward_kinematics(d, act)
    newton = forward_kinematics(d, act)
    assert thesis.success and newton.converged
    assert pose_distance(thesis.pose, newton.pose, 1.5) <= 1e-6
    np.testing.assert_allclose(inverse_kinematics(d, thesis.pose), act, atol=1e-6)


def test_a_general_geometry_is_refused_with_the_reason():
    from support import perturbed

    with pytest.raises(ValueError, match="axes not radial, base points off their radial axes, actuator offsets"):
        thesis_forward_kinematics(perturbed(DEFAULT, 1), inverse_kinematics(DEFAULT, DEFAULT.reset_pose))
    with pytest.raises(ValueError, match="thesis layout"):
        branch_screws(perturbed(DEFAULT, 1, offsets=False), 0.0, 0.0, 1.0)
    # Other platform anchors keep the thesis layout: the screw route still applies.
    other = Design(1000, 1500, 2000, platform_inner_radius=800, platform_outer_radius=1300)
    assert thesis_forward_kinematics(other, inverse_kinematics(other, other.reset_pose)).success
