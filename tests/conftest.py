"""Shared fixtures (the default design, a local dask cluster) and the xdist groups of the
suite's test files."""

from __future__ import annotations

from pathlib import Path

import pytest
from support import DEFAULT

from hybridpm import Design
from hybridpm.engine import Engine


@pytest.fixture
def design() -> Design:
    return DEFAULT


#: The open local engine of :func:`local_engine`, if any.
_LOCAL: list[Engine] = []


@pytest.fixture(scope="session")
def local_engine():
    """An engine on a local dask cluster of two worker processes, shared by the tests of the
    "engine" group (see GROUPS) and stopped when the group is done
    (:func:`pytest_runtest_teardown`): starting one costs seconds of CPU, and idle workers'
    heartbeats would cost CPU through the rest of the run."""
    with Engine(workers=2) as engine:
        _LOCAL.append(engine)
        yield engine
        _LOCAL.clear()


#: Test files that share one xdist worker (``--dist loadgroup``, see ``addopts`` in
#: pyproject.toml).  "engine": the numba kernels of hybridpm.optimize take about 40 s of CPU
#: to compile on a cold cache, in every process that compiles them, and the files that run
#: on a local dask cluster share one (:func:`local_engine`).  "browser": the browser tests'
#: files share one app and one Chromium (package fixtures in tests/app/conftest.py; starting
#: them costs seconds).  Every other file is a group of its own, so that a module's
#: fixtures start once.
GROUPS = {
    "engine": (
        "optimize/",
        "app/test_views_design.py",
        "cli/test_cli_optimize.py",
        "analysis/test_tolerance.py",
        "analysis/test_workspace.py",
    ),
    "browser": ("app/test_browser",),
}
#: The longest groups, handed out first so that no worker is left with one at the end.
LONGEST = ("browser", "engine", "app/test_start.py")


def group_of(item: pytest.Item) -> str:
    path = item.path.relative_to(Path(__file__).parent).as_posix()
    return next((g for g, files in GROUPS.items() if path.startswith(files)), path)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        item.add_marker(pytest.mark.xdist_group(group_of(item)))
        if "local_engine" in getattr(item, "fixturenames", ()) and group_of(item) != "engine":
            # Elsewhere the shared cluster could already be stopped (pytest_runtest_teardown).
            raise pytest.UsageError(f"{item.nodeid} uses local_engine outside the engine group")
    rank = {group: k for k, group in enumerate(LONGEST)}
    items.sort(key=lambda item: rank.get(group_of(item), len(rank)))


def pytest_runtest_teardown(item: pytest.Item, nextitem: pytest.Item | None) -> None:
    # A group's tests run one after another on one worker: after its last, its cluster stops.
    if _LOCAL and (nextitem is None or group_of(nextitem) != group_of(item)):
        _LOCAL.pop().close()
