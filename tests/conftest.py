"""Shared fixtures and hypothesis strategies."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume
from hypothesis import strategies as st

from hybridpm import Design, conditioning, reachability

DEFAULT = Design(1000.0, 1500.0, 2000.0)
IMIDAS = Design(1500.0, 2000.0, 4000.0)


@pytest.fixture
def design() -> Design:
    return DEFAULT


def pose_box(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the random poses: a box around the reset pose."""
    s = design.stroke
    hi = np.array([0.3 * s, 0.3 * s, 1.3 * s, 0.35, 0.35, 0.8])
    lo = -hi
    lo[2] = 0.7 * s
    return lo, hi


def well_posed(design: Design, poses) -> np.ndarray:
    """Reachable and away from singularities."""
    return reachability(design, poses).ok & (np.atleast_1d(conditioning(design, poses)[0]) > 1e-2)


@st.composite
def reachable_poses(draw, design: Design = DEFAULT):
    """Hypothesis strategy: well-posed poses (6,) of ``design``."""
    lo, hi = pose_box(design)
    pose = np.array([draw(st.floats(a, b)) for a, b in zip(lo, hi, strict=True)])
    assume(well_posed(design, pose)[0])
    return pose


def random_poses(design: Design, n: int, seed: int = 0) -> np.ndarray:
    """``n`` well-posed poses drawn uniformly in :func:`pose_box`."""
    rng = np.random.default_rng(seed)
    lo, hi = pose_box(design)
    found = np.empty((0, 6))
    while len(found) < n:
        cand = rng.uniform(lo, hi, (4 * n, 6))
        found = np.concatenate([found, cand[well_posed(design, cand)]])
    return found[:n]


@pytest.fixture(scope="module")
def app():
    """The app served in-process on a free port, one per test module."""
    from app.server import HybridApp

    server = HybridApp(port=0)
    yield server
    server.stop()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """A headless Chromium (Debian's) driven by Playwright, one per test module."""
    from browser import CHROMIUM, CHROMIUM_ARGS
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=CHROMIUM,
            args=CHROMIUM_ARGS,
            headless=True,
            viewport={"width": 1400, "height": 900},
            accept_downloads=True,
        )
        yield context
        context.close()
