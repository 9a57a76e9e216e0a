"""The batch evaluation against the ordinary core functions, design by design."""

from __future__ import annotations

import numpy as np
import pytest
from support import DEFAULT, perturbed

from hybridpm.optimize import OBJECTIVES, DesignCheck, load_task
from hybridpm.optimize.batch import MEASURES, evaluate_batch, evaluate_vectors, prepare

TASK = {
    "trajectory": "circle:300:2",
    "samples": 40,
    "workspace": {
        "center": [0, 0, 2000],
        "size": 400,
        "points": 2,
        "tilt": 10,
        "tilt_directions": 3,
    },
    "load": {
        "mass": 100,
        "payload": 20,
        "payload_offset": [100, 0, 50],
        "motor_inertia": 0.5,
        "rod_mass": 3,
    },
    "requirements": {
        "min_conditioning": 0.3,
        "max_motor_speed": 0.3,
        "max_force": 900,
        "min_stiffness": 113000,
    },
    "variables": {"inner_radius": [500, 1500], "outer_radius": [800, 2500]},
    "objectives": list(MEASURES),
}


def _designs(task, count: int, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    for x in rng.uniform(*task.bounds, (count, 2)):
        try:
            out.append(task.design(x))
        except ValueError:
            pass
    return out


#: A dense trajectory: its pose groups prove reachability and conditioning (the other
#: task's are mostly checked pose by pose).
DENSE = {
    **TASK,
    "samples": 400,
    "workspace": {"center": [0, 0, 2000], "size": 300, "points": 2},
    "requirements": {"min_conditioning": 0.05, "max_torque": 2000},
    "objectives": ["footprint", "peak_torque", "peak_force", "orientation_error"],
}


@pytest.mark.parametrize("spec", [TASK, DENSE], ids=["sparse", "dense"])
@pytest.mark.parametrize("kind", ["thesis", "perturbed"])
def test_batch_measures_and_violations_equal_the_core_functions(kind, spec):
    task = load_task(spec)
    measures = [OBJECTIVES[name].fast for name in task.objectives]
    designs = _designs(task, 24, 3)
    if kind == "perturbed":
        designs = [perturbed(d, seed) for seed, d in enumerate(designs)]
    result = evaluate_batch(designs, prepare(task, measures), measures)
    compared = 0
    for i, design in enumerate(designs):
        check = DesignCheck(design, task)
        reference = check.violations()
        np.testing.assert_allclose(
            result.violations[i], list(reference.values()), rtol=1e-7, atol=1e-12
        )
        if reference["reachability"] > 0:
            assert result.first_unreachable[i] == np.argmax(~check.reachable)
            continue
        for name in measures:
            value, pose = result.measures[name][0][i], result.measures[name][1][i]
            expected, _ = OBJECTIVES[name].reference(check)
            assert value == pytest.approx(expected, rel=1e-7), name
            if pose >= 0:  # the pose reported attains the value (ties may pick another)
                single = task.poses[pose]
                assert _at_pose(name, check, pose) == pytest.approx(expected, rel=1e-7), (
                    name,
                    single,
                )
        compared += 1
    assert compared >= 5


def _at_pose(name: str, check: DesignCheck, pose: int) -> float:
    if name == "conditioning":
        return check.inverse_condition[pose]
    if name == "peak_torque":
        return np.max(np.abs(check.efforts[pose, :3]))
    if name == "peak_force":
        return np.max(np.abs(check.efforts[pose, 3:]))
    if name == "position_error":
        return check.ellipsoid.position_axes[pose, 0]
    if name == "stiffness":
        return check.translational_stiffness[pose] * 1e-3  # N/mm
    return np.degrees(check.ellipsoid.orientation_axes[pose, 0])


def test_conditioning_certificates_give_the_exact_minimum_over_many_poses():
    task = load_task(
        {
            "workspace": {
                "center": [0, 0, 2000],
                "size": 400,
                "points": 5,
                "ranges": {"yaw": [-40, 40]},
                "range_points": 7,
            },
            "variables": {"inner_radius": [600, 1200], "outer_radius": [1300, 1800]},
            "objectives": ["conditioning"],
            "requirements": {"leg_radius": 0},
        }
    )
    designs = _designs(task, 6, 5) + [DEFAULT]
    result = evaluate_batch(designs, prepare(task, ["conditioning"]), ["conditioning"])
    reached = 0
    for i, design in enumerate(designs):
        check = DesignCheck(design, task)
        if check.reachable.all():
            reached += 1
            assert result.measures["conditioning"][0][i] == pytest.approx(
                check.inverse_condition.min(), rel=1e-9
            )
    assert reached >= 2


def test_designs_from_variable_vectors_evaluate_as_design_objects():
    task = load_task(TASK)
    X = np.random.default_rng(9).uniform(*task.bounds, (30, 2))
    prepared = prepare(task, MEASURES)
    valid, from_vectors = evaluate_vectors(X, prepared, MEASURES)
    designs = [task.design(x) for x in X[valid]]
    from_designs = evaluate_batch(designs, prepared, MEASURES)
    np.testing.assert_array_equal(from_vectors.violations, from_designs.violations)
    np.testing.assert_array_equal(from_vectors.first_unreachable, from_designs.first_unreachable)
    for name in MEASURES:
        for a, b in zip(from_vectors.measures[name], from_designs.measures[name], strict=True):
            np.testing.assert_array_equal(a, b, err_msg=name)
