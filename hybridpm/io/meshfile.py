"""Triangle surfaces as mesh files for CAD and mesh tools: binary STL, PLY or OBJ, written by
trimesh.  The files carry no unit: the coordinates are in the design unit (mm for the app),
in single precision or better (a tenth of a micrometre at 2.5 m)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: The formats written, by file name extension.
MESH_FORMATS = ("stl", "ply", "obj")


def mesh_format(name: str | Path) -> str:
    """The format of a mesh file name by its extension; ValueError for another one."""
    fmt = Path(name).suffix.lower().lstrip(".")
    if fmt not in MESH_FORMATS:
        accepted = ", ".join(f".{f}" for f in MESH_FORMATS)
        raise ValueError(f"{Path(name).name}: a mesh file ends in {accepted}")
    return fmt


def mesh_bytes(vertices, faces, fmt: str) -> bytes:
    """The file of the surface with ``vertices`` (V, 3) and ``faces`` (F, 3) in ``fmt`` (one
    of ``MESH_FORMATS``); ValueError for a surface without faces."""
    if fmt not in MESH_FORMATS:
        raise ValueError(f"unknown mesh format {fmt!r}; use one of {', '.join(MESH_FORMATS)}")
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if not len(faces):
        raise ValueError("the surface is empty: nothing is reachable")
    # Imported here: trimesh takes half a second to load, which a command line that only
    # checks a file name (or writes no mesh) would pay at its start.
    import trimesh

    # process=False: the faces go out as given (merging would also join separate pieces).
    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float), faces, process=False)
    data = mesh.export(file_type=fmt)
    return data if isinstance(data, bytes) else data.encode("utf-8")


def write_mesh(path: str | Path, vertices, faces) -> None:
    """Write the surface to ``path`` in the format its extension names."""
    Path(path).write_bytes(mesh_bytes(vertices, faces, mesh_format(path)))
