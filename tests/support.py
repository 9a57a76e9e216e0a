"""Shared test data: the thesis designs, random well-posed poses, perturbed machines; the
checks of a triangle surface (closed and oriented, the volume it encloses); the sub-commands
of a command-line parser."""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from hybridpm import Design, conditioning, constraint_jacobians, reachability
from hybridpm.model.design import LegGeometry
from hybridpm.model.legs import RADIAL_AXES

DEFAULT = Design(1000.0, 1500.0, 2000.0)
IMIDAS = Design(1500.0, 2000.0, 4000.0)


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


def perturbed(design: Design, seed: int, size: float = 0.01, offsets: bool = True) -> Design:
    """``design`` built with errors: points moved by about ``size`` of the outer radius
    (platform anchors off their plane too), axes tilted by about ``size`` rad, offsets."""
    rng = np.random.default_rng(seed)
    r = design.outer_radius
    axes = RADIAL_AXES + rng.normal(0.0, size, (6, 3))
    return design.with_changes(
        geometry=LegGeometry(
            base_points=design.base_points + rng.normal(0.0, size * r, (6, 3)),
            platform_points=design.platform_points + rng.normal(0.0, size * r, (6, 3)),
            joint_axes=axes,
            actuator_offsets=(
                np.concatenate([rng.normal(0.0, size, 3), rng.normal(0.0, size * r, 3)])
                if offsets
                else None
            ),
        )
    )


def first_kind_pose(design: Design = DEFAULT) -> np.ndarray:
    """A first-kind singular pose: the yaw at the reset height where det J_x changes sign
    (the first sign change from yaw 0), bisected to rounding."""

    def det(yaw):
        return np.linalg.det(constraint_jacobians(design, [0, 0, design.stroke, 0, 0, yaw])[0])

    yaws = np.linspace(0.0, np.pi, 181)
    signs = np.sign([det(y) for y in yaws])
    k = np.flatnonzero(signs[:-1] != signs[1:])[0]
    lo, hi = yaws[k], yaws[k + 1]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if np.sign(det(mid)) == np.sign(det(lo)) else (lo, mid)
    return np.array([0.0, 0.0, design.stroke, 0.0, 0.0, 0.5 * (lo + hi)])


def zero_length_pose(design: Design, leg: int) -> np.ndarray:
    """A pose (6,) of zero orientation where leg ``leg`` (0-based) has exactly zero length:
    its platform anchor on its base point (checked exact in floating point, as for whole
    numbers, or the congruent platform whose every leg then has zero length)."""
    base, platform = design.base_points[leg], design.platform_points[leg]
    shift = base - platform
    assert np.array_equal(platform + shift, base) and np.array_equal(shift - base, -platform)
    return np.concatenate([shift, np.zeros(3)])


@st.composite
def zero_length_cases(draw):
    """Hypothesis strategy: (design, leg, pose) with leg ``leg`` of zero length at ``pose``,
    on the thesis design or a perturbed one with its anchors rounded to whole units."""
    design = DEFAULT
    if draw(st.booleans()):
        built = perturbed(DEFAULT, draw(st.integers(0, 2**16)))
        design = built.with_changes(
            geometry=LegGeometry(
                base_points=np.round(built.base_points),
                platform_points=np.round(built.platform_points),
                joint_axes=built.geometry.joint_axes,
                actuator_offsets=built.geometry.actuator_offsets,
            )
        )
    leg = draw(st.integers(0, 5))
    return design, leg, zero_length_pose(design, leg)


def enclosed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """The volume a closed, outward-oriented triangle surface encloses (divergence theorem)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def assert_closed_and_oriented(faces: np.ndarray) -> None:
    """Every directed edge a->b is matched by as many b->a: closed, consistently oriented."""
    edges = Counter(
        map(tuple, np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]))
    )
    assert all(edges[(b, a)] == count for (a, b), count in edges.items())


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The sub-command parsers of a command-line parser, by name, in the order it lists them."""
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
