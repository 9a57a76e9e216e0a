"""The surface of a constant-orientation workspace: a closed triangle mesh around the
reachable grid nodes, and those boundary nodes.  Lengths are in the unit of the grid's axes
(the design unit of a :class:`~hybridpm.analysis.workspace.PositionWorkspace`)."""

from __future__ import annotations

import itertools

import numpy as np

from .workspace import PositionWorkspace

# The 12 edges of a grid cell as pairs of its 8 corners (corner c at offset _CORNERS[c]).
_CORNERS = np.array(list(itertools.product((0, 1), repeat=3)))
_EDGES = np.array(
    [
        (a, b)
        for a in range(8)
        for b in range(a + 1, 8)
        if np.abs(_CORNERS[a] - _CORNERS[b]).sum() == 1
    ]
)
_EDGE_MIDPOINTS = 0.5 * (_CORNERS[_EDGES[:, 0]] + _CORNERS[_EDGES[:, 1]])


def boundary_surface(inside: np.ndarray, axes: tuple) -> tuple[np.ndarray, np.ndarray]:
    """A closed, outward-oriented triangle surface around the True nodes of a grid.

    Naive surface nets: one vertex in every cell whose corners differ, at the mean of the
    midpoints of its edges that cross the boundary, and one quad across every grid edge
    that does.  Nodes beyond the grid count as outside, so the surface always closes.

    Parameters
    ----------
    inside : array (n0, n1, n2) of bool
    axes : tuple of three arrays (n0,), (n1,), (n2,)
        Equally spaced node coordinates along x, y and z (at least two each).

    Returns
    -------
    vertices : array (V, 3)
    faces : array (F, 3) of int
        Counter-clockwise seen from outside.
    """
    h = np.array([a[1] - a[0] for a in axes])
    origin = np.array([a[0] for a in axes]) - h  # node 0 of the padded grid
    pad = np.pad(inside, 1)
    m = np.array(inside.shape) + 1  # cells of the padded grid
    corners = np.stack([pad[i : i + m[0], j : j + m[1], k : k + m[2]] for i, j, k in _CORNERS])
    crossing = corners[_EDGES[:, 0]] != corners[_EDGES[:, 1]]  # (12, cells)
    count = crossing.sum(axis=0)
    cells = np.nonzero(count)
    offset = crossing[:, cells[0], cells[1], cells[2]].T @ _EDGE_MIDPOINTS
    offset /= count[cells][:, None]
    vertices = origin + (np.stack(cells, axis=1) + offset) * h
    ids = np.full(tuple(m), -1)
    ids[cells] = np.arange(len(cells[0]))
    quads = []
    for k in range(3):
        k1, k2 = (k + 1) % 3, (k + 2) % 3
        lo, hi = [slice(None)] * 3, [slice(None)] * 3
        lo[k], hi[k] = slice(0, -1), slice(1, None)
        below = pad[tuple(lo)]
        p = np.nonzero(below != pad[tuple(hi)])
        # The four cells around the grid edge from node p along axis k, counter-clockwise
        # about +e_k; reversed where the inside is on the far side.
        quad = []
        for d1, d2 in ((1, 1), (0, 1), (0, 0), (1, 0)):
            c = list(p)
            c[k1], c[k2] = p[k1] - d1, p[k2] - d2
            quad.append(ids[tuple(c)])
        quad = np.stack(quad, axis=1)
        inward = ~below[p]
        quad[inward] = quad[inward, ::-1]
        quads.append(quad)
    q = np.concatenate(quads)
    return vertices, np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])


def boundary_nodes(inside: np.ndarray) -> np.ndarray:
    """True at the True nodes of a grid with a False (or off-grid) face neighbour."""
    pad = np.pad(inside, 1)
    interior = inside.copy()
    for k in range(3):
        for shift in (0, 2):
            window = [slice(1, -1)] * 3
            window[k] = slice(shift, shift + inside.shape[k])
            interior &= pad[tuple(window)]
    return inside & ~interior


def workspace_surface(ws: PositionWorkspace) -> tuple[np.ndarray, np.ndarray]:
    """:func:`boundary_surface` of a workspace's reachable nodes: vertices (V, 3) in the
    design unit and faces (F, 3); both empty for an empty workspace."""
    if not ws.inside.any():
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=int)
    return boundary_surface(ws.inside, ws.axes)
