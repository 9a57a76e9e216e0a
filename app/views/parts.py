"""The meshes the views draw, built once per construction for every session of a server.

A new tab draws the same parts as the tabs before it (most often of the same design), and
building them with trimesh took about a third of a session's start; here each is built
once and kept as read-only arrays, which viser copies into its messages.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np
import trimesh

from hybridpm import Design
from hybridpm.model import meshes


class Mesh(NamedTuple):
    """Vertices (V, 3) and faces (F, 3) of a mesh, read-only."""

    vertices: np.ndarray
    faces: np.ndarray


def _frozen(mesh: trimesh.Trimesh) -> Mesh:
    vertices, faces = np.array(mesh.vertices), np.array(mesh.faces)
    vertices.flags.writeable = faces.flags.writeable = False
    return Mesh(vertices, faces)


#: Constructions whose parts are kept (a session's recent designs, across sessions).
KEPT = 16


@lru_cache(maxsize=KEPT)
def design_parts(design: Design) -> dict[str, Mesh]:
    """The parts the construction alone shapes (design unit): "base" (the base plate),
    "ujoints" (the U-joints and motor bodies) and "plate" (the platform plate, in the
    platform's frame); see :mod:`hybridpm.model.meshes`."""
    return {
        "base": _frozen(meshes.base_plate(design)),
        "ujoints": _frozen(meshes.universal_joints(design)),
        "plate": _frozen(meshes.platform_plate(design)),
    }


@lru_cache(maxsize=1)
def unit_parts() -> dict[str, Mesh]:
    """The unit shapes scaled at draw time: "rod" (:func:`~hybridpm.model.meshes.unit_rod`)
    and "ball" (:func:`~hybridpm.model.meshes.ball`)."""
    return {"rod": _frozen(meshes.unit_rod()), "ball": _frozen(meshes.ball())}
