"""Shared fixtures: the default design, the app served in-process and headless Chromium."""

from __future__ import annotations

import pytest
from support import DEFAULT

from hybridpm import Design


@pytest.fixture
def design() -> Design:
    return DEFAULT
