"""Stiffness summaries for views: the live readout of one pose and the map of a slice.

- :func:`stiffness_readout`: the weakest translational and rotational stiffness, the
  compliance ellipsoids and the deflection under a load at one commanded pose.
- :func:`stiffness_map`: the weakest stiffnesses over a grid of positions with one
  orientation (a z-plane, or the grid of a constant-orientation workspace), NaN outside
  the workspace.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.design import Design
from ..model.units import DEFAULT_LENGTH_UNIT, si_design
from .compliance import Compliance, compliance, compliance_from, weakest_stiffness
from .deflection import deflection, springs_at_hand
from .elastic import ActuatorStiffness, PlatformLoad
from .inputs import orientation_arg
from .reachable import reachable_grid
from .stiffness_kernel import gram
from .workspace import search_box

#: Most grid nodes of one stiffness map: beyond it a ValueError, not a MemoryError.
MAX_MAP_NODES = 4_000_000


@dataclass(frozen=True)
class StiffnessReadout:
    """Live stiffness figures of one commanded pose (SI).

    Attributes
    ----------
    min_translational, min_rotational : float
        Weakest stiffnesses (N/m, N m/rad) at the loaded equilibrium (the pose itself when
        unloaded); NaN at a second-kind singularity, 0 along a first-kind one.
    compliance : Compliance
        Principal stiffnesses, directions and compliance-ellipsoid semi-axes (one pose).
    stiffness : array (6, 6)
        K at the loaded equilibrium (:func:`hybridpm.analysis.stiffness.stiffness_matrix`).
    deflection, deflection_linear : arrays (6,)
        Exact and linear deflection (dp in m, dphi in rad); zeros when unloaded, NaN when
        the exact one is not found (a singular pose).
    """

    min_translational: float
    min_rotational: float
    compliance: Compliance
    stiffness: np.ndarray
    deflection: np.ndarray
    deflection_linear: np.ndarray


def stiffness_readout(
    design: Design,
    pose,
    actuators: ActuatorStiffness,
    load: PlatformLoad | None = None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
    jacobians: tuple[np.ndarray, np.ndarray] | None = None,
    readings=None,
) -> StiffnessReadout:
    """The stiffness readout of a commanded pose (6,) under ``load`` (None: unloaded).

    ``jacobians`` (J_x (6, 6), J_q (6,), design unit) and ``readings`` (6,), the actuator
    values of the pose, when already at hand (a live view's pose state): they replace the
    leg geometry at the commanded pose, with the same result (see
    :func:`~hybridpm.analysis.deflection.deflection`).
    """
    pose = np.asarray(pose, dtype=float)
    if pose.shape != (6,):
        raise ValueError(f"pose must have shape (6,), got {pose.shape}")
    if jacobians is not None and stewart:
        raise ValueError("jacobians at hand are the hybrid's: not for the Stewart counterpart")
    length = si_design(design, length_unit).characteristic_length
    if load is None or load.is_zero:
        if jacobians is None:
            part = compliance(design, pose, actuators, None, length_unit, stewart=stewart)
        else:
            part = _unloaded_at_hand(design, pose, actuators, jacobians, readings, length_unit)
        K, exact, linear = part.stiffness, np.zeros(6), np.zeros(6)
    else:
        d = deflection(
            design,
            pose,
            actuators,
            load,
            length_unit,
            stewart=stewart,
            jacobians=jacobians,
            readings=readings,
        )
        K, exact, linear = d.stiffness, d.exact, d.linear
        part = compliance_from(K, length, load.conservative)
    return StiffnessReadout(
        float(part.min_translational), float(part.min_rotational), part, K, exact, linear
    )


def _unloaded_at_hand(
    design: Design,
    pose,
    actuators: ActuatorStiffness,
    jacobians: tuple[np.ndarray, np.ndarray],
    readings=None,
    length_unit=DEFAULT_LENGTH_UNIT,
) -> Compliance:
    """:func:`~hybridpm.analysis.compliance.compliance` of the unloaded platform at one pose
    (6,) from its J_x (6, 6) and J_q (6,) (design unit) and readings (6,) at hand:
    K = A^T diag(k) A with A = diag(J_q)^-1 J_x in SI, infinite at a second-kind pose."""
    length = si_design(design, length_unit).characteristic_length
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        springs = springs_at_hand(
            design, np.reshape(pose, (1, 6)), actuators, jacobians, readings, length_unit
        )
        K = gram(springs.rows, springs.k)[:, :, 0]
    return compliance_from(K, length, True, springs.second_kind)


@dataclass(frozen=True)
class StiffnessMap:
    """The weakest stiffnesses over a grid of positions with one orientation.

    Attributes
    ----------
    axes : tuple of three arrays (n0,), (n1,), (n2,)
        x, y and z of the grid nodes (design unit).
    orientation : array (3,)
        (roll, pitch, yaw), radians.
    reachable : array (n0, n1, n2) of bool
        The workspace (:func:`hybridpm.analysis.reachable.reachable_grid`).
    translational, rotational : arrays (n0, n1, n2)
        Weakest translational (N/m) and rotational (N m/rad) stiffness; NaN outside the
        workspace.
    """

    axes: tuple
    orientation: np.ndarray
    reachable: np.ndarray
    translational: np.ndarray
    rotational: np.ndarray


def plane_axes(
    design: Design,
    z: float,
    resolution: int = 100,
    orientation=(0.0, 0.0, 0.0),
    *,
    stewart: bool = False,
) -> tuple:
    """Axes of a z-plane slice over the workspace's search box: (x (n,), y (n,), [z])."""
    box = search_box(design, orientation_arg(orientation), stewart=stewart)
    if not (isinstance(resolution, int) and resolution >= 2):
        raise ValueError(f"resolution must be an integer >= 2, got {resolution!r}")
    return tuple(np.linspace(*box[k], resolution) for k in range(2)) + (np.array([float(z)]),)


def stiffness_map(
    design: Design,
    actuators: ActuatorStiffness,
    axes,
    orientation=(0.0, 0.0, 0.0),
    load: PlatformLoad | None = None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    leg_radius: float | None = None,
    stewart: bool = False,
) -> StiffnessMap:
    """Weakest stiffnesses on the grid axes[0] x axes[1] x axes[2] (design unit) with one
    orientation (radians), each node an equilibrium under ``load`` (conservative).

    At most ``MAX_MAP_NODES`` nodes.  :func:`plane_axes` gives a z-plane; the axes of a
    :class:`hybridpm.analysis.workspace.PositionWorkspace` give its whole grid.
    """
    rpy = orientation_arg(orientation)
    coords = tuple(np.asarray(a, dtype=float).ravel() for a in axes)
    if len(coords) != 3:
        raise ValueError(f"axes must be three 1-D arrays, got {len(coords)}")
    shape = tuple(len(c) for c in coords)
    if np.prod(shape, dtype=float) > MAX_MAP_NODES:
        raise ValueError(f"a stiffness map holds at most {MAX_MAP_NODES:,} nodes, got {shape}")
    reachable = reachable_grid(design, rpy, coords, leg_radius, stewart=stewart)
    idx = np.nonzero(reachable)
    poses = np.empty((len(idx[0]), 6))
    for k in range(3):
        poses[:, k] = coords[k][idx[k]]
    poses[:, 3:] = rpy
    maps = [np.full(shape, np.nan), np.full(shape, np.nan)]
    for out, values in zip(
        maps,
        weakest_stiffness(design, poses, actuators, load, length_unit, stewart=stewart),
        strict=True,
    ):
        out[idx] = values
    return StiffnessMap(coords, rpy, reachable, *maps)
