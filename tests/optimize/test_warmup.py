"""The warm-up of the compiled kernels (``hybridpm compile-kernels``): every kernel, with
the argument types of a real evaluation, so that what it caches is what a run loads."""

from __future__ import annotations

from test_batch import DENSE, TASK, _designs

from hybridpm.cli.main import main
from hybridpm.optimize import OBJECTIVES, load_task
from hybridpm.optimize.batch import evaluate_batch, evaluate_vectors, prepare
from hybridpm.optimize.warmup import KERNELS, compile_kernels


def test_the_warm_up_compiles_every_kernel_with_the_types_of_real_evaluations():
    compile_kernels()
    assert all(kernel.signatures for kernel in KERNELS)
    for spec in (TASK, DENSE):
        task = load_task(spec)
        measures = [OBJECTIVES[name].fast for name in task.objectives]
        prepared = prepare(task, measures)
        evaluate_batch(_designs(task, 6, 1), prepared, measures)
        low, high = task.bounds
        evaluate_vectors(low + [[0.3, 0.4], [0.6, 0.5]] * (high - low), prepared, measures)
    # A real evaluation with other types would have compiled a second version.
    assert [len(kernel.signatures) for kernel in KERNELS] == [1] * len(KERNELS)


def test_the_command_compiles_the_kernels_and_says_so(capsys):
    assert main(["compile-kernels"]) == 0
    assert "kernels are ready" in capsys.readouterr().out
