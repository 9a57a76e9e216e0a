"""Shared fixtures: the default design and a local dask cluster."""

from __future__ import annotations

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
