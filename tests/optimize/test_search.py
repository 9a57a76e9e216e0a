"""The search against a brute-force grid; its fronts re-checked pose by pose."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from hybridpm.analysis.compliance import min_stiffness
from hybridpm.analysis.limits import check_limits
from hybridpm.engine import Engine
from hybridpm.kinematics.jacobian import conditioning
from hybridpm.optimize import OBJECTIVES, DesignCheck, load_task, optimize
from hybridpm.optimize.search import SearchProgress

POSES = [[0, 0, 2000, 0, 0, 0], [300, -200, 1800, 10, -5, 20], [-200, 100, 2300, -8, 6, -30]]
BEST_CONDITIONING = {
    "poses": POSES,
    "requirements": {"min_conditioning": 0.05},
    "variables": {"inner_radius": [500, 1500], "outer_radius": [800, 2500]},
    "objectives": ["conditioning"],
    "search": {"population": 24, "generations": 20, "seed": 3},
}


def _grid_best(task, inner, outer, value):
    """The feasible grid design with the smallest ``value(check)`` (brute force)."""
    best, where = np.inf, None
    for a in inner:
        for b in outer:
            if b <= a:
                continue
            check = DesignCheck(task.design([a, b]), task)
            if any(v > 0 for v in check.violations().values()):
                continue
            if value(check) < best:
                best, where = value(check), (a, b)
    return best, where


def test_the_best_design_is_within_a_grid_spacing_of_the_brute_force_best():
    task = load_task(BEST_CONDITIONING)
    inner, outer = np.linspace(500, 1500, 21), np.linspace(800, 2500, 21)
    best, where = _grid_best(task, inner, outer, lambda c: -c.inverse_condition.min())
    best = -best
    result = optimize(task, workers=1)
    assert len(result.front) == 1
    found = result.front[0]
    d = found.design
    assert abs(d.inner_radius - where[0]) <= inner[1] - inner[0]
    assert abs(d.outer_radius - where[1]) <= outer[1] - outer[0]
    assert found.objectives["conditioning"] >= best - 1e-12  # at least as good as the grid


def test_every_returned_design_meets_the_task_pose_by_pose_and_the_front_is_non_dominated():
    task = load_task(
        {**BEST_CONDITIONING, "objectives": ["footprint", "conditioning"]}
    ).with_search(20, 10, 1)
    calls = []
    result = optimize(task, workers=1, progress=calls.append)
    assert len(result.front) >= 3 and result.evaluations == 200
    assert isinstance(calls[-1], SearchProgress) and calls[-1].evaluations == 200
    assert calls[-1].seconds_left == 0 and set(calls[-1].best) == {"footprint", "conditioning"}
    for f in result.front:
        assert f.feasible
        for i, pose in enumerate(task.poses):
            assert check_limits(f.design, pose).ok[0], i
            assert conditioning(f.design, pose)[0] >= 0.05
        assert f.objectives["footprint"] == f.design.outer_radius
        assert f.objectives["conditioning"] == pytest.approx(
            conditioning(f.design, task.poses)[0].min()
        )
        assert f.objectives["conditioning"] == pytest.approx(
            conditioning(f.design, task.poses[f.worst_pose])[0]
        )
    signs = np.array([OBJECTIVES[n].sign for n in task.objectives])
    F = np.array([[f.objectives[n] for n in task.objectives] for f in result.front]) * signs
    for i in range(len(F)):
        dominated = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        assert not dominated.any()


def test_an_unsatisfiable_task_says_which_requirement_fails_most():
    task = load_task({**BEST_CONDITIONING, "poses": [[0, 0, 4500, 0, 0, 0]]}).with_search(8, 2, 1)
    result = optimize(task, workers=1)
    assert result.front == [] and result.feasible_fraction == 0
    assert result.most_failed()[0] == "reachability"
    assert result.failures["reachability"] + result.failures["valid_design"] == pytest.approx(1.0)
    assert result.least_violating is not None


def test_a_cancelled_search_stops_and_says_so():
    task = load_task(BEST_CONDITIONING).with_search(8, 50, 1)
    stop = threading.Event()

    def progress(p: SearchProgress) -> None:
        if p.generation == 3:
            stop.set()

    result = optimize(task, workers=1, progress=progress, cancel=stop)
    assert result.cancelled and result.evaluations < 8 * 50
    assert len(result.front) == 1  # the best of the last finished generation


def test_a_stiffness_requirement_is_honoured_and_binds():
    spec = {
        **BEST_CONDITIONING,
        "requirements": {"min_conditioning": 0.05, "min_stiffness": 106300},
        "stiffness": {"motor": 4e8, "piston": 1e8},
        "objectives": ["footprint"],
    }
    task = load_task(spec)
    free = load_task({**spec, "requirements": {"min_conditioning": 0.05}})
    inner, outer = np.linspace(500, 1500, 11), np.linspace(800, 2500, 18)
    best, where = _grid_best(task, inner, outer, lambda c: c.design.outer_radius)
    unbound, _ = _grid_best(free, inner, outer, lambda c: c.design.outer_radius)
    assert unbound < best  # the requirement excludes the smallest designs
    found = optimize(task, workers=1).front[0]
    # Independent route: the core's weakest stiffness pose by pose (N/m -> N/mm).
    weakest = min_stiffness(found.design, task.poses, 4e8, 1e8, 1e-3)[0]
    assert found.feasible and np.all(weakest * 1e-3 >= 106300)
    assert abs(found.design.outer_radius - where[1]) <= outer[1] - outer[0]


def test_stiffness_as_an_objective_is_the_weakest_over_the_task():
    task = load_task({**BEST_CONDITIONING, "objectives": ["stiffness"]}).with_search(12, 6, 2)
    found = optimize(task, workers=1).front[0]
    weakest = min_stiffness(found.design, task.poses, 4e8, 1e8, 1e-3)[0] * 1e-3
    assert found.objectives["stiffness"] == pytest.approx(weakest.min(), rel=1e-12)
    assert found.worst_poses["stiffness"] == int(np.argmin(weakest))


class _Threads(Engine):
    """A serial engine that says it has ``threads`` worker threads and keeps the sizes of
    the blocks of every map."""

    def __init__(self, threads: int):
        super().__init__(workers=1)
        self.threads, self.maps = threads, []

    @property
    def workers(self) -> int:
        return self.threads

    def map(self, fn, batches, *shared, **options):
        self.maps.append([len(b) for b in batches])
        return super().map(fn, batches, *shared, **options)


@pytest.mark.parametrize(
    ("threads", "population", "blocks"),
    [(2, 40, [20, 20]), (2, 100, [25] * 4), (3, 40, [14, 13, 13])],
)
def test_a_generation_goes_in_equal_blocks_a_multiple_of_the_worker_threads(
    threads, population, blocks
):
    task = load_task(
        {**BEST_CONDITIONING, "search": {"population": population, "generations": 2, "seed": 3}}
    )
    engine = _Threads(threads)
    result = optimize(task, engine=engine)
    assert engine.maps[0] == blocks  # the first generation
    # The blocks do not change the results: the same front as the serial engine's (whose
    # blocks differ from three threads').
    reference = optimize(task, workers=1)
    front = [(f.design.inner_radius, f.design.outer_radius, f.objectives) for f in result.front]
    assert front == [
        (f.design.inner_radius, f.design.outer_radius, f.objectives) for f in reference.front
    ]
