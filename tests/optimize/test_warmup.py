"""The warm-up of the compiled kernels (``hybridpm compile-kernels``): every kernel, with
the argument types of a real evaluation, so that what it caches is what a run loads; and a
run that will compile them says so."""

from __future__ import annotations

from pathlib import Path

from test_batch import DENSE, TASK, _designs

from hybridpm.cli.main import main
from hybridpm.optimize import OBJECTIVES, load_task
from hybridpm.optimize.batch import evaluate_batch, evaluate_vectors, prepare
from hybridpm.optimize.warmup import KERNELS, compile_kernels, kernels_cached

SMALLEST = Path(__file__).resolve().parents[2] / "assets" / "tasks" / "smallest.json"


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
    assert kernels_cached()


def test_a_kernel_missing_from_the_cache_is_seen_and_an_optimisation_says_it_compiles(
    monkeypatch, capsys
):
    smallest = ["optimize", str(SMALLEST), "--population", "4"]
    smallest += ["--generations", "1", "--workers", "1"]
    compile_kernels()
    assert main(smallest) == 0
    assert "compiling the evaluation kernels" not in capsys.readouterr().err
    # A kernel whose cache index is missing or stale (numba then loads no entry of it).
    monkeypatch.setattr(KERNELS[1]._cache._cache_file, "_load_index", lambda: {})
    assert not kernels_cached()
    assert main(smallest) == 0
    assert "compiling the evaluation kernels first" in capsys.readouterr().err
