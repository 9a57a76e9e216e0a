"""The optimiser's compiled kernels brought into numba's disk cache before they are needed.

The first evaluation on a machine compiles the kernels of :mod:`.jacobians`, :mod:`.lanes`
and :mod:`.proofs`: about 50 s of CPU, during which a run shows no progress.  Every later
process loads them from the cache beside the modules in under a second.
:func:`compile_kernels` (``hybridpm compile-kernels``) pays that once, at set-up, instead
of in a user's first optimisation or in the first test that evaluates a design.

Each kernel is called once on a small task with the argument types of a real evaluation
(the arrays :class:`~.jacobians.Pairs` and :func:`~.batch.group_proofs` build), so the
cached code is the code a run loads.
"""

from __future__ import annotations

import pickle

import numpy as np

from .batch import MEASURES, group_proofs, prepare
from .designs import DesignArrays
from .jacobians import Pairs, _grams, _measures, _near
from .proofs import _proofs
from .task import load_task

#: The compiled kernels the evaluation calls from Python (each brings in the compiled code
#: it calls, such as :func:`.lanes.solve`).
KERNELS = (_measures, _grams, _near, _proofs)

#: A task with every part a kernel reads: a trajectory with a load (efforts, speeds), a
#: pose box (pose groups and their proofs), a conditioning requirement (the certificates).
_TASK = {
    "trajectory": "circle:300:2",
    "samples": 64,
    "workspace": {"center": [0, 0, 2000], "size": 200, "points": 2},
    "load": {"mass": 100, "motor_inertia": 0.5, "rod_mass": 3},
    "requirements": {"min_conditioning": 0.05},
    "variables": {"inner_radius": [500, 1500]},
    "objectives": ["footprint"],
}


def kernels_cached() -> bool:
    """Whether numba's disk cache holds every kernel of the evaluation, fresh (else the
    first evaluation in a process compiles them).  True when it cannot tell."""
    try:
        return all(kernel._cache._cache_file._load_index() for kernel in KERNELS)
    except (AttributeError, OSError, EOFError, pickle.UnpicklingError):  # numba's internals
        return True


def compile_kernels() -> None:
    """Compile (or load from numba's cache) every kernel of the design evaluation."""
    task = load_task(_TASK)
    prepared = prepare(task, list(MEASURES))
    arrays = DesignArrays.of_designs([task.design([1000.0])], task.requirements)
    pairs = Pairs(arrays, prepared)
    di, pi = np.zeros(2, dtype=np.int64), np.arange(2)
    with np.errstate(all="ignore"):
        pairs.measures(di, pi, [0.05, -1.0], True, True, True, (True, True), (1e5, 1e6))
        pairs.grams(di, pi)
        group_proofs(arrays, prepared, 0.05)
