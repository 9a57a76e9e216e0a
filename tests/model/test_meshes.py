"""The unit shapes the legs are drawn with."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from hybridpm.model import meshes


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """What a renderer that averages face normals at each vertex (three.js's
    computeVertexNormals) gives, area-weighted, normalised."""
    tri = vertices[faces]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    out = np.zeros_like(vertices)
    for corner in range(3):
        np.add.at(out, faces[:, corner], face)
    return out / np.linalg.norm(out, axis=1)[:, None]


@pytest.mark.parametrize("sections", [3, 8, 24])
def test_the_unit_rod_is_a_closed_outward_prism_from_z0_to_z1(sections):
    rod = meshes.unit_rod(sections)
    v, f = np.asarray(rod.vertices), np.asarray(rod.faces)
    assert v[:, 2].min() == 0.0 and v[:, 2].max() == 1.0
    np.testing.assert_allclose(np.hypot(v[:, 0], v[:, 1]).max(), 1.0)
    # The volume of the n-gon prism (positive: the faces are wound outwards), and every
    # edge is shared by two faces once the caps' rim vertices are merged with the side's.
    assert rod.volume == pytest.approx(0.5 * sections * np.sin(2 * np.pi / sections), rel=1e-12)
    assert trimesh.Trimesh(v, f).is_watertight


def test_the_rods_side_stays_lit_from_the_side_however_the_rod_is_stretched():
    rod = meshes.unit_rod()
    v, f = np.asarray(rod.vertices), np.asarray(rod.faces)
    side = np.abs(np.hypot(v[:, 0], v[:, 1]) - 1.0) < 1e-12
    side &= np.isin(np.arange(len(v)), f[: 2 * 24].ravel())  # the side faces' vertices
    for scale in ([1.0, 1.0, 1.0], [20.0, 20.0, 2000.0]):
        normals = _vertex_normals(v * scale, f)
        np.testing.assert_allclose(normals[side, 2], 0.0, atol=1e-12)  # horizontal
        radial = v[side, :2] / np.linalg.norm(v[side, :2], axis=1)[:, None]
        # Outwards, within the half-section the triangulation tilts them by.
        assert np.all(np.sum(normals[side, :2] * radial, axis=1) > np.cos(np.pi / 24))
