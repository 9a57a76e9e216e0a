"""The workspace's surface: closed and oriented around the reachable grid nodes, within a cell
of the true boundary, enclosing the volume; empty for an empty workspace."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from support import DEFAULT, assert_closed_and_oriented, enclosed_volume

from hybridpm.analysis.workspace import constant_orientation_workspace
from hybridpm.analysis.workspace_surface import boundary_surface, workspace_surface


def _cube_grid(n: int, lo: float = -1.0, hi: float = 1.0) -> tuple:
    h = (hi - lo) / n
    axis = lo + (np.arange(n) + 0.5) * h
    return (axis, axis, axis), np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1)


@settings(max_examples=25, deadline=None)
@given(
    n=st.integers(12, 28),
    centre=st.tuples(*[st.floats(-0.2, 0.2)] * 3),
    semi=st.tuples(*[st.floats(0.3, 0.75)] * 3),
)
def test_boundary_surface_of_an_ellipsoid_is_closed_and_encloses_its_volume(n, centre, semi):
    axes, grid = _cube_grid(n)
    inside = np.sum(((grid - centre) / semi) ** 2, axis=-1) < 1.0
    vertices, faces = boundary_surface(inside, axes)
    assert_closed_and_oriented(faces)
    h = 2.0 / n
    # Every vertex lies within a cell diagonal of the true boundary.
    radial = np.sqrt(np.sum(((vertices - centre) / semi) ** 2, axis=-1))
    assert np.all(np.abs(radial - 1.0) * min(semi) <= math.sqrt(3) * h)
    exact = 4.0 / 3.0 * math.pi * np.prod(semi)
    area = 4.0 * math.pi * max(semi) ** 2
    assert abs(enclosed_volume(vertices, faces) - exact) < 0.5 * h * area


def test_a_workspaces_surface_is_that_of_its_grid_and_empty_when_nothing_is_reachable():
    ws = constant_orientation_workspace(DEFAULT, resolution=16, refine_bounds=False)
    vertices, faces = workspace_surface(ws)
    expected = boundary_surface(ws.inside, ws.axes)
    np.testing.assert_array_equal(vertices, expected[0])
    np.testing.assert_array_equal(faces, expected[1])
    # A roll no leg reaches: nothing inside, no surface.
    tilted = constant_orientation_workspace(DEFAULT, (math.radians(80), 0, 0), 8)
    assert not tilted.inside.any()
    vertices, faces = workspace_surface(tilted)
    assert vertices.shape == (0, 3) and faces.shape == (0, 3)
