"""The design arrays of a task's variable vectors against Design objects built one by one."""

from __future__ import annotations

import numpy as np
import pytest

from hybridpm.analysis.reachable import LimitBounds
from hybridpm.optimize import OBJECTIVES, DesignCheck, load_task
from hybridpm.optimize.designs import DesignArrays, task_designs

BASE = {"poses": [[0, 0, 2000, 0, 0, 0]], "objectives": ["footprint"]}


def _limits_equal(a: LimitBounds, b: LimitBounds) -> None:
    assert vars(a).keys() == vars(b).keys()
    for name, value in vars(a).items():
        other = getattr(b, name)
        if isinstance(value, tuple):
            assert [c is None for c in value] == [c is None for c in other], name
            for x, y in zip(value, other, strict=True):
                if x is not None:
                    np.testing.assert_array_equal(x, y, err_msg=name)
        elif isinstance(value, np.ndarray):
            np.testing.assert_array_equal(value, other, err_msg=name)
        else:
            assert value == other, name


@pytest.mark.parametrize(
    "fields",
    [
        {"variables": {"inner_radius": [500, 1500], "outer_radius": [800, 2500]}},
        {
            "variables": {
                "inner_radius": [400, 1600],
                "outer_radius": [700, 2600],
                "stroke": [1600, 2800],
                "platform_outer_radius": [900, 2000],
            },
            "fixed": {"platform_inner_radius": 600},
            "requirements": {"motor_margin": 5, "piston_margin": 30, "leg_radius": 40},
            "home": [0, 0, 2000, 0, 0, 0],
        },
        {
            "variables": {"inner_radius": [500, 1500], "platform_inner_radius": [300, 900]},
            "fixed": {"outer_radius": 1400, "stroke": 1000},
            "requirements": {"motor_margin": 80, "piston_margin": 10},
        },
    ],
)
def test_task_designs_equal_the_designs_built_one_by_one(fields):
    task = load_task({**BASE, **fields})
    rng = np.random.default_rng(4)
    X = rng.uniform(*task.bounds, (40, len(task.variables)))
    X[0] = task.bounds[0]  # the corner: often invalid
    valid, arrays = task_designs(task, X)
    designs = []
    for x, ok in zip(X, valid, strict=True):
        try:
            designs.append(task.design(x))
        except ValueError:
            assert not ok
            continue
        assert ok
    reference = DesignArrays.of_designs(designs, task.requirements)
    assert len(arrays) == len(designs) >= 5
    for name in ("base", "platform", "tangents", "normals", "length"):
        np.testing.assert_array_equal(getattr(arrays, name), getattr(reference, name), name)
    assert (arrays.flat, arrays.planar) == (reference.flat, reference.planar)
    _limits_equal(arrays.limits, reference.limits)
    footprint = OBJECTIVES["footprint"].reference
    np.testing.assert_array_equal(
        arrays.footprint, [footprint(DesignCheck(d, task))[0] for d in designs]
    )


def test_no_valid_design_gives_no_arrays():
    task = load_task(
        {**BASE, "variables": {"inner_radius": [500, 1500], "outer_radius": [800, 2500]}}
    )
    valid, arrays = task_designs(task, np.array([[1200.0, 900.0], [np.nan, 2000.0]]))
    assert not valid.any() and arrays is None
