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


@pytest.fixture(scope="module")
def local_engine():
    """An engine on a local dask cluster of two worker processes, one per test module:
    starting one takes seconds, and its idle workers' heartbeats would cost CPU through
    the rest of the run."""
    with Engine(workers=2) as engine:
        yield engine


#: Test files that share one xdist worker (``--dist loadgroup``, see ``addopts`` in
#: pyproject.toml): the numba kernels of hybridpm.optimize take about 40 s of CPU to compile
#: on a cold cache, in every process that compiles them.  Every other file is a group of its
#: own, so that a module's fixtures (a dask cluster, a server, a browser) start once.
#: The browser tests' files are one group too: they share one app and one Chromium
#: (package fixtures in tests/app/conftest.py; starting them costs seconds).
GROUPS = {
    "numba": ("optimize/", "app/test_views_design.py", "cli/test_cli_optimize.py"),
    "browser": ("app/test_browser",),
}
#: The longest groups, handed out first so that no worker is left with one at the end.
LONGEST = ("browser", "numba", "analysis/test_workspace.py", "app/test_start.py")


def group_of(item: pytest.Item) -> str:
    path = item.path.relative_to(Path(__file__).parent).as_posix()
    return next((g for g, files in GROUPS.items() if path.startswith(files)), path)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        item.add_marker(pytest.mark.xdist_group(group_of(item)))
    rank = {group: k for k, group in enumerate(LONGEST)}
    items.sort(key=lambda item: rank.get(group_of(item), len(rank)))
