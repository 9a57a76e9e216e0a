"""The search: pymoo's NSGA-II (GA for one objective) over the task's design variables,
its populations evaluated on the engine of :mod:`hybridpm.engine` in blocks of designs.

Constraints are pymoo's inequality constraints G <= 0: one per requirement (how far it is
missed, :meth:`~hybridpm.optimize.check.DesignCheck.violations`) and one for a valid design
(outer radii above inner radii), with pymoo's constraint domination (feasible designs
first, then the least violation).  The blocks and their order do not depend on the engine,
so a seed gives the same front serially, on a local cluster and on an external one.

Every design the search returns is re-checked against the task pose by pose with the
ordinary core functions (:class:`~hybridpm.optimize.check.DesignCheck`); its values are
the re-check's.  Use :func:`optimize` from a background thread with ``progress`` and
``cancel`` (an object with ``is_set()``, e.g. a :class:`threading.Event`).

Over 400 lines: the pymoo problem, the blocks sent to the engine and the re-check of the
front are one search loop with one progress and cancellation path.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..engine import Cancelled, CancelToken, Engine
from ..model.design import Design
from ..parallel import retain_freed_memory
from .batch import Prepared, evaluate_vectors, prepare
from .check import REQUIREMENTS, DesignCheck
from .objectives import OBJECTIVES
from .task import Task

#: Designs per block sent to a worker, about: a generation goes in equal blocks, as many as
#: a multiple of the engine's worker threads, so that each thread has as many designs (a
#: population of 40 in blocks of 24 and 16 kept one of two workers idle for a third of
#: the time).  The results do not depend on the blocks: each design is evaluated on its
#: own (the fronts of one seed are compared across engines, whose blocks differ).
BLOCK = 24
#: Designs per block of the re-check of the returned designs (on the engine too).
RECHECK_BLOCK = 4
#: What stands for the objectives of a design that is not evaluated (pymoo needs numbers).
UNEVALUATED = 1e30
#: Names of the constraint columns: the requirements, then the design's validity.
CONSTRAINTS = REQUIREMENTS + ("valid_design",)


@dataclass(frozen=True)
class SearchProgress:
    """What :func:`optimize` reports after each block of designs.

    Attributes
    ----------
    evaluations, total : int
        Designs evaluated so far and in all (population x generations).
    generation : int
        The generation being evaluated (1-based).
    best : dict
        Objective name -> best value among the feasible designs so far (absent if none).
    seconds, seconds_left : float
        Time since the start and the estimated time to the end.
    """

    evaluations: int
    total: int
    generation: int
    best: dict
    seconds: float
    seconds_left: float


@dataclass(frozen=True)
class FrontDesign:
    """One design of the result, re-checked against the task with the core functions.

    Attributes
    ----------
    design : Design
    objectives : dict
        Name -> value in the objective's unit.
    feasible : bool
        Every requirement met at every task pose.
    violations : dict
        Requirement name -> how far it is missed (0 when met).
    worst_poses : dict
        Objective name -> index into ``Task.poses`` of the pose that gives its value
        (objectives of the design alone, such as the footprint, are absent).
    worst_pose : int
        The pose to replay: the worst pose of the first objective that has one, else the
        worst-conditioned pose.
    """

    design: Design
    objectives: dict
    feasible: bool
    violations: dict
    worst_poses: dict
    worst_pose: int

    def as_dict(self) -> dict:
        """Plain values for JSON: the design's parameters (mm) and the objectives."""
        d = self.design
        return {
            "design": {
                "inner_radius": d.inner_radius,
                "outer_radius": d.outer_radius,
                "stroke": d.stroke,
                "platform_inner_radius": d.platform_inner,
                "platform_outer_radius": d.platform_outer,
            },
            "objectives": dict(self.objectives),
            "feasible": self.feasible,
            "worst_pose": self.worst_pose,
        }


@dataclass(frozen=True)
class OptimizationResult:
    """The outcome of :func:`optimize`.

    Attributes
    ----------
    front : list of FrontDesign
        The non-dominated feasible designs (one for a single objective), sorted by the
        first objective; empty when no design in the bounds satisfies the task.
    evaluations : int
        Designs evaluated.
    feasible_fraction : float
        Share of the evaluated designs that met every requirement.
    failures : dict
        Constraint name (:data:`CONSTRAINTS`) -> share of the evaluated designs missing it.
    workers, seconds : int, float
        Worker threads of the engine and the wall time.
    cancelled : bool
        Stopped by the cancellation token (the front is the last finished generation's).
    rejected : int
        Designs of the search's front that the re-check found infeasible (left out).
    """

    task: Task
    front: list
    evaluations: int
    feasible_fraction: float
    failures: dict
    workers: int
    seconds: float
    cancelled: bool = False
    rejected: int = 0
    least_violating: Design | None = field(default=None, repr=False)

    def most_failed(self) -> tuple[str, float]:
        """The requirement missed by most evaluated designs and that share."""
        name = max(self.failures, key=lambda k: self.failures[k])
        return name, self.failures[name]

    def chart(self, x: str, y: str) -> tuple[np.ndarray, np.ndarray]:
        """Values (K,) of objectives ``x`` and ``y`` over the front, for a scatter chart."""
        for name in (x, y):
            if name not in self.task.objectives:
                raise ValueError(f"{name!r} is not an objective of the task")
        return (
            np.array([f.objectives[x] for f in self.front]),
            np.array([f.objectives[y] for f in self.front]),
        )

    def as_dict(self) -> dict:
        """The ``--json`` object of ``hybridpm optimize``."""
        return {
            "pareto": [f.as_dict() for f in self.front],
            "evaluations": self.evaluations,
            "feasible_fraction": self.feasible_fraction,
            "workers": self.workers,
            "seconds": self.seconds,
            "objectives": list(self.task.objectives),
            "failures": dict(self.failures),
            "cancelled": self.cancelled,
            "rejected": self.rejected,
        }


def evaluate_block(block: np.ndarray, prepared: Prepared) -> tuple[np.ndarray, np.ndarray]:
    """Objectives F (n, n_obj), minimised, and constraints G (n, n_con) of a block of
    variable vectors (n, n_var): the function the engine maps over blocks."""
    # The evaluation frees and allocates the same temporaries block after block.
    retain_freed_memory()
    task = prepared.task
    objectives = [OBJECTIVES[name] for name in task.objectives]
    n = len(block)
    F = np.full((n, len(objectives)), UNEVALUATED)
    G = np.zeros((n, len(CONSTRAINTS)))
    fast = [o.fast for o in objectives if o.fast is not None]
    valid, result = evaluate_vectors(block, prepared, fast)
    for i in np.flatnonzero(~valid):
        G[i, -1] = _invalidity(task, block[i])
    if result is None:
        return F, G
    rows = np.flatnonzero(valid)
    G[rows, :-1] = result.violations
    reachable = result.violations[:, 0] == 0
    for k, objective in enumerate(objectives):
        if objective.fast is not None:
            values = result.measures[objective.fast][0]
        else:
            values = np.array(
                [
                    objective.reference(DesignCheck(task.design(block[i]), task))[0]
                    if ok
                    else np.nan
                    for i, ok in zip(rows, reachable, strict=True)
                ]
            )
        F[rows, k] = np.where(np.isfinite(values), objective.sign * values, UNEVALUATED)
    return F, G


def _invalidity(task: Task, x: np.ndarray) -> float:
    """How far an invalid variable vector is from a valid design: above 1, more than a
    valid design that misses reachability at every pose."""
    values = {**task.fixed, **dict(zip(task.variable_names, x, strict=True))}
    inner = values.get("inner_radius")
    outer = values.get("outer_radius")
    p_in = values.get("platform_inner_radius", inner)
    p_out = values.get("platform_outer_radius", outer)
    gap = max(inner - outer, p_in - p_out)
    return 1.0 + max(gap, 0.0) / max(outer, p_out)


def optimize(
    task: Task,
    *,
    engine: Engine | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Callable[[SearchProgress], None] | None = None,
    cancel: CancelToken | None = None,
) -> OptimizationResult:
    """Search the task's design variables for its objectives under its requirements.

    Parameters
    ----------
    task : Task
        With its search settings (``population``, ``generations``, ``seed``; see
        :meth:`Task.with_search`).
    engine : Engine, optional
        Where to evaluate (kept open); by default one is made from ``workers`` or
        ``scheduler`` (see :class:`hybridpm.engine.Engine`) and closed at the end.
    progress : callable(SearchProgress), optional
    cancel : object with ``is_set()``, optional
        When set, the search stops and returns the last finished generation's front with
        ``cancelled=True``.
    """
    start = time.perf_counter()
    own = engine is None
    if own:
        engine = Engine(workers=workers, scheduler=scheduler)
    try:
        search = _Search(task, engine, progress, cancel, start)
        search.run()
        return search.result(engine.workers)
    finally:
        if own:
            engine.close()


class _Search:
    """The generation loop (pymoo's ask and tell) and its bookkeeping."""

    def __init__(self, task: Task, engine: Engine, progress, cancel, start: float):
        self.task, self.engine, self.progress, self.cancel = task, engine, progress, cancel
        self.start = start
        measures = [OBJECTIVES[n].fast for n in task.objectives if OBJECTIVES[n].fast]
        self.prepared = prepare(task, measures)
        self.total = task.population * task.generations
        self.threads = engine.workers
        self.X, self.F, self.G = [], [], []
        self.evaluations = 0
        self.cancelled = False
        self.opt = None

    def run(self) -> None:
        # pymoo takes about 2 s to import: only a search pays that.
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.algorithms.soo.nonconvex.ga import GA
        from pymoo.core.evaluator import Evaluator
        from pymoo.core.problem import Problem
        from pymoo.problems.static import StaticProblem
        from pymoo.termination import get_termination

        task = self.task
        lo, hi = task.bounds
        n_obj = len(task.objectives)
        problem = Problem(n_var=len(lo), n_obj=n_obj, n_ieq_constr=len(CONSTRAINTS), xl=lo, xu=hi)
        kind = NSGA2 if n_obj > 1 else GA
        algorithm = kind(pop_size=task.population, eliminate_duplicates=True)
        algorithm.setup(
            problem,
            termination=get_termination("n_gen", task.generations),
            seed=task.seed,
            verbose=False,
        )
        generation = 0
        while algorithm.has_next():
            generation += 1
            pop = algorithm.ask()
            try:
                F, G = self._evaluate(pop.get("X"), generation)
            except Cancelled:
                self.cancelled = True
                break
            Evaluator().eval(StaticProblem(problem, F=F, G=G), pop)
            algorithm.tell(infills=pop)
            self.opt = algorithm.opt

    def _evaluate(self, X: np.ndarray, generation: int) -> tuple[np.ndarray, np.ndarray]:
        runs = max(1, round(len(X) / (BLOCK * self.threads)))
        blocks = np.array_split(X, max(1, min(runs * self.threads, len(X))))
        done = self.evaluations

        def report(count: int, total: int) -> None:
            if self.progress is None:
                return
            evaluated = done + round(count / total * len(X))
            elapsed = time.perf_counter() - self.start
            left = elapsed / max(evaluated, 1) * max(self.total - evaluated, 0)
            self.progress(
                SearchProgress(evaluated, self.total, generation, self._best(), elapsed, left)
            )

        parts = self.engine.map(
            evaluate_block, blocks, self.prepared, progress=report, cancel=self.cancel
        )
        F = np.concatenate([p[0] for p in parts])
        G = np.concatenate([p[1] for p in parts])
        self.X.append(X)
        self.F.append(F)
        self.G.append(G)
        self.evaluations += len(X)
        return F, G

    def _best(self) -> dict:
        if not self.F:
            return {}
        F, G = np.concatenate(self.F), np.concatenate(self.G)
        ok = np.all(G <= 0, axis=1)
        if not ok.any():
            return {}
        out = {}
        for k, name in enumerate(self.task.objectives):
            sign = OBJECTIVES[name].sign
            out[name] = float(sign * np.min(F[ok, k]))
        return out

    def result(self, workers: int) -> OptimizationResult:
        task = self.task
        if self.X:
            X, G = np.concatenate(self.X), np.concatenate(self.G)
        else:
            X, G = np.empty((0, len(task.variables))), np.empty((0, len(CONSTRAINTS)))
        bad = G > 0
        failures = {
            name: float(np.mean(bad[:, k])) if len(G) else 0.0 for k, name in enumerate(CONSTRAINTS)
        }
        feasible = ~bad.any(axis=1)
        front, rejected = [], 0
        if self.opt is not None:
            chosen = self.opt.get("X")[np.all(self.opt.get("G") <= 0, axis=1)]
            blocks = [chosen[s : s + RECHECK_BLOCK] for s in range(0, len(chosen), RECHECK_BLOCK)]
            # The prepared task is on the workers already: nothing new to send.
            parts = self.engine.map(recheck_block, blocks, self.prepared)
            for checked in (c for part in parts for c in part):
                if checked.feasible:
                    front.append(checked)
                else:
                    rejected += 1
        front = _non_dominated(front, task)
        least = None
        if not feasible.any() and len(X):
            valid = bad[:, -1] == 0
            if valid.any():
                total = np.where(valid, G[:, :-1].sum(axis=1), np.inf)
                least = task.design(X[int(np.argmin(total))])
        return OptimizationResult(
            task=task,
            front=front,
            evaluations=self.evaluations,
            feasible_fraction=float(np.mean(feasible)) if len(G) else 0.0,
            failures=failures,
            workers=workers,
            seconds=time.perf_counter() - self.start,
            cancelled=self.cancelled,
            rejected=rejected,
            least_violating=least,
        )


def recheck_block(X: np.ndarray, prepared: Prepared) -> list:
    """:func:`recheck` of the designs of variable vectors X (n, n_var) against the
    prepared task, the function the engine maps over the returned designs."""
    task = prepared.task
    return [recheck(task.design(x), task) for x in X]


def recheck(design: Design, task: Task) -> FrontDesign:
    """``design`` checked against ``task`` pose by pose with the ordinary core functions."""
    check = DesignCheck(design, task)
    violations = check.violations()
    feasible = all(v == 0 for v in violations.values())
    objectives, worst = {}, {}
    for name in task.objectives:
        value, pose = OBJECTIVES[name].reference(check) if feasible else (math.nan, None)
        objectives[name] = value
        if pose is not None:
            worst[name] = pose
    if worst:
        worst_pose = worst[next(iter(worst))]
    elif violations["reachability"] > 0:
        worst_pose = int(np.argmax(~check.reachable))
    else:
        worst_pose = int(np.argmin(check.inverse_condition))
    return FrontDesign(design, objectives, feasible, violations, worst, worst_pose)


def _non_dominated(front: list, task: Task) -> list:
    """The designs no other design of ``front`` dominates, sorted by the first objective."""
    if not front:
        return front
    signs = np.array([OBJECTIVES[n].sign for n in task.objectives])
    F = np.array([[f.objectives[n] for n in task.objectives] for f in front]) * signs
    keep = [
        i
        for i in range(len(front))
        if not np.any(np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1))
    ]
    kept = [front[i] for i in keep]
    return sorted(kept, key=lambda f: signs[0] * f.objectives[task.objectives[0]])
