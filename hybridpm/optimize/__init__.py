"""Design for a task: construction parameters optimised against what the manipulator must do.

- :mod:`.task`: the task file (JSON) and its checks (:func:`load_task`, :func:`task_from_poses`).
- :mod:`.objectives`: the registry of objectives (:data:`OBJECTIVES`).
- :mod:`.check`: one design checked pose by pose with the core functions (the reference).
- :mod:`.batch`: many designs against every task pose at once (the search's evaluation).
- :mod:`.search`: NSGA-II (pymoo) on the engine of :mod:`hybridpm.engine` (:func:`optimize`).
"""

from .check import REQUIREMENTS, DesignCheck
from .objectives import OBJECTIVES, Objective
from .search import FrontDesign, OptimizationResult, SearchProgress, optimize, recheck
from .task import Task, TaskError, load_task, parse_task, task_from_poses

__all__ = [
    "OBJECTIVES",
    "REQUIREMENTS",
    "DesignCheck",
    "FrontDesign",
    "Objective",
    "OptimizationResult",
    "SearchProgress",
    "Task",
    "TaskError",
    "load_task",
    "optimize",
    "parse_task",
    "recheck",
    "task_from_poses",
]
