"""Newton forward kinematics: round trips, assembly modes and failures."""

import numpy as np
import pytest
from hypothesis import given, settings
from support import DEFAULT, IMIDAS, random_poses, reachable_poses

from hybridpm import Design, forward_kinematics, inverse_kinematics
from hybridpm.model.pose import pose_distance

APPENDIX_C = np.array(
    [np.radians(105), np.radians(87), np.radians(112.61986495), 1.42929552, 1.0, 1.42929552]
)


def _relative_pose_error(design, found, true):
    scale = np.maximum(np.linalg.norm(true[..., :3], axis=-1), design.characteristic_length)
    return pose_distance(found, true, design.characteristic_length) / scale


@settings(max_examples=150, deadline=None)
@given(reachable_poses())
def test_round_trip_from_the_home_guess(pose):
    act = inverse_kinematics(DEFAULT, pose)
    res = forward_kinematics(DEFAULT, act)
    assert res.converged, res.status
    assert _relative_pose_error(DEFAULT, res.pose, pose) <= 1e-9


def test_batched_round_trip_started_away_from_the_answer():
    for design in (DEFAULT, IMIDAS):
        poses = random_poses(design, 2000, seed=7)
        rng = np.random.default_rng(8)
        guess = poses * (1 + rng.uniform(-0.05, 0.05, poses.shape)) + rng.uniform(
            -0.05, 0.05, poses.shape
        )
        res = forward_kinematics(design, inverse_kinematics(design, poses), guess)
        assert res.converged.all()
        assert np.max(_relative_pose_error(design, res.pose, poses)) <= 1e-9
        single = forward_kinematics(design, inverse_kinematics(design, poses[5]), guess[5])
        np.testing.assert_allclose(single.pose, res.pose[5], atol=1e-9)
        assert single.iterations == res.iterations[5]


def test_appendix_c_input_is_reproduced():
    d = Design(1.0, 1.5, 1.0)
    res = forward_kinematics(d, APPENDIX_C)
    assert res.converged and res.residual < 1e-9
    back = inverse_kinematics(d, res.pose)
    np.testing.assert_allclose(back, APPENDIX_C, atol=1e-12)


def test_assembly_modes_are_distinct_solutions_sorted_by_distance():
    pose = np.array([60.0, -40.0, 1900.0, 0.1, -0.08, 0.25])
    act = inverse_kinematics(DEFAULT, pose)
    res = forward_kinematics(DEFAULT, act, pose, all_modes=True)
    assert res.pose.shape[0] >= 2 and res.converged.all()
    np.testing.assert_allclose(res.pose[0], pose, atol=1e-8)
    for p in res.pose:
        np.testing.assert_allclose(inverse_kinematics(DEFAULT, p), act, atol=1e-8)
    d = pose_distance(
        res.pose, np.broadcast_to(pose, res.pose.shape), DEFAULT.characteristic_length
    )
    assert np.all(np.diff(d) >= 0)
    assert np.min(d[1:]) > 1e-3


def test_hopeless_inputs_report_non_convergence():
    act = np.array(
        [
            [1.5, 1.5, 1.5, 10.0, 10.0, 8000.0],  # piston 3 longer than the others allow
            [1.5, 1.5, 1.5, 100.0, 6000.0, 100.0],  # the same for piston 2
        ]
    )
    res = forward_kinematics(DEFAULT, act)
    assert not res.converged.any()
    assert np.isnan(res.pose).all()
    assert set(res.status) <= {"not converged", "wrong branch", "singular"}


def test_a_singular_solution_is_not_returned_as_good():
    # Platform flat in the base plane: the pistons are parallel (first kind) and leg 1
    # lies on its radial axis (second kind).
    pose = np.array([0.0, 300.0, 0.0, 0.0, 0.0, 0.0])
    res = forward_kinematics(DEFAULT, inverse_kinematics(DEFAULT, pose), pose + [1, 1, 1, 0, 0, 0])
    assert not res.converged and res.status in {"singular", "not converged", "wrong branch"}
    assert np.isnan(res.pose).all()


@pytest.mark.parametrize(
    "act, message",
    [
        ([1, 1, 1, 1, 1], "shape"),
        ([np.nan, 1, 1, 1, 1, 1], "finite"),
        ([1, 1, 1, 1, -1, 1], "positive"),
        ([1, 1, 1, 1, 1e308, 1], "piston lengths must be at most 1.5e\\+09"),
    ],
)
def test_bad_actuators(act, message):
    with pytest.raises(ValueError, match=message):
        forward_kinematics(DEFAULT, act)
    with pytest.raises(ValueError, match=message):
        forward_kinematics(DEFAULT, act, all_modes=True)


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_a_degenerate_start_is_not_converged_in_both_solvers():
    # From the pose 0 every leg of the congruent platform has zero length: no direction.
    act = inverse_kinematics(DEFAULT, DEFAULT.reset_pose)
    one = forward_kinematics(DEFAULT, act, np.zeros(6))
    batch = forward_kinematics(
        DEFAULT, np.stack([act, act]), np.stack([np.zeros(6), DEFAULT.reset_pose])
    )
    assert one.status == batch.status[0] == "not converged" and not one.converged
    assert one.iterations == batch.iterations[0] == 0
    assert one.residual == batch.residual[0] == pytest.approx(2000.0)
    assert np.isnan(one.pose).all() and batch.converged.tolist() == [False, True]


def test_single_and_batched_solvers_agree_on_every_outcome():
    # The one-pose path is a separate implementation for latency: same iterations, same
    # answers (near singular poses the iterates are chaotic, so those are left out).
    poses = random_poses(DEFAULT, 40, seed=31)
    rng = np.random.default_rng(32)
    act = inverse_kinematics(DEFAULT, poses)
    act = np.concatenate([act, [[1.5, 1.5, 1.5, 10.0, 10.0, 8000.0]]])
    guess = np.concatenate(
        [poses * (1 + rng.uniform(-0.1, 0.1, poses.shape)), [DEFAULT.reset_pose]]
    )
    batch = forward_kinematics(DEFAULT, act, guess)
    for i in range(len(act)):
        one = forward_kinematics(DEFAULT, act[i], guess[i])
        assert one.status == batch.status[i] and one.iterations == batch.iterations[i]
        np.testing.assert_allclose(one.pose, batch.pose[i], rtol=0, atol=1e-9)
    assert {"converged", "not converged"} <= set(batch.status)


def test_a_batch_larger_than_a_chunk_gives_the_same_answers_as_its_parts():
    from hybridpm.kinematics.forward import _CHUNK

    poses = random_poses(DEFAULT, 300, seed=41)
    reps = np.tile(poses, (_CHUNK // 300 + 2, 1))
    act = inverse_kinematics(DEFAULT, reps)
    act[::7, 5] = 8000.0  # some hopeless ones among them
    whole = forward_kinematics(DEFAULT, act)
    assert len(act) > _CHUNK and whole.converged.any() and not whole.converged.all()
    part = forward_kinematics(DEFAULT, act[-500:])
    np.testing.assert_array_equal(whole.status[-500:], part.status)
    np.testing.assert_array_equal(whole.pose[-500:], part.pose)
    np.testing.assert_array_equal(whole.iterations[-500:], part.iterations)
