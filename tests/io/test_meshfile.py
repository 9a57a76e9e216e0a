"""Mesh files: each format read back by trimesh gives the surface written (to float32),
closed and enclosing the same volume; bad names and empty surfaces are refused."""

from __future__ import annotations

import io

import numpy as np
import pytest
import trimesh
from support import DEFAULT, assert_closed_and_oriented, enclosed_volume

from hybridpm.analysis.workspace import constant_orientation_workspace
from hybridpm.analysis.workspace_surface import workspace_surface
from hybridpm.io.meshfile import MESH_FORMATS, mesh_bytes, mesh_format, write_mesh


@pytest.fixture(scope="module")
def surface():
    ws = constant_orientation_workspace(DEFAULT, (0.1, -0.05, 0.3), 20, refine_bounds=False)
    return workspace_surface(ws)


@pytest.mark.parametrize("fmt", MESH_FORMATS)
def test_a_written_surface_reads_back_as_written(fmt, surface, tmp_path):
    vertices, faces = surface
    path = tmp_path / f"workspace.{fmt.upper()}"  # the extension in any case
    write_mesh(path, vertices, faces)
    assert path.read_bytes() == mesh_bytes(vertices, faces, fmt)
    back = trimesh.load(io.BytesIO(path.read_bytes()), file_type=fmt, process=False)
    # STL stores each triangle's corners; PLY and OBJ the shared vertices.
    corners, read = vertices[faces], np.asarray(back.vertices)[np.asarray(back.faces)]
    np.testing.assert_allclose(read, corners, rtol=0, atol=1e-6 * np.abs(vertices).max())
    if fmt != "stl":
        assert_closed_and_oriented(np.asarray(back.faces))
    assert back.volume == pytest.approx(enclosed_volume(vertices, faces), rel=1e-6)


def test_bad_names_and_an_empty_surface_are_refused(surface):
    assert [mesh_format(n) for n in ("a.stl", "b.Ply", "dir/c.OBJ")] == ["stl", "ply", "obj"]
    for name in ("a.step", "noextension", "a.stl.gz"):
        with pytest.raises(ValueError, match="a mesh file ends in .stl, .ply, .obj"):
            mesh_format(name)
    with pytest.raises(ValueError, match="unknown mesh format 'step'"):
        mesh_bytes(*surface, "step")
    with pytest.raises(ValueError, match="the surface is empty"):
        mesh_bytes(np.zeros((0, 3)), np.zeros((0, 3), dtype=int), "stl")
