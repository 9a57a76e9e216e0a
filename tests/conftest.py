"""Shared fixtures: the default design and one local dask cluster for the whole run."""

from __future__ import annotations

import pytest
from support import DEFAULT

from hybridpm import Design
from hybridpm.engine import Engine


@pytest.fixture
def design() -> Design:
    return DEFAULT


@pytest.fixture(scope="session")
def local_engine():
    """An engine on a local dask cluster of two worker processes, started once per run
    (starting one takes seconds); tests must leave it as they found it."""
    with Engine(workers=2) as engine:
        yield engine
