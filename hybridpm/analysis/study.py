"""Design studies: the workspace, accuracy, dexterity and stiffness figures of designs over a
grid of inner and outer radii (thesis chapter 6), computed on the engine of
:mod:`hybridpm.engine`."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from ..engine import Engine
from ..model.design import Design
from ..model.units import DEFAULT_LENGTH_UNIT
from .accuracy import (
    DEFAULT_MOTOR_SIGMA,
    DEFAULT_PISTON_SIGMA,
    actuator_sigmas,
    dexterity,
    error_ellipsoid,
)
from .compliance import min_stiffness
from .elastic import DEFAULT_MOTOR_STIFFNESS, DEFAULT_PISTON_STIFFNESS
from .inputs import Progress, count_arg
from .limits import leg_radius_arg
from .orientation import orientation_workspace
from .workspace import MAX_RESOLUTION, constant_orientation_workspace

#: Most designs (pairs of radii) of one design study.
MAX_STUDY_DESIGNS = 10_000
#: Roll angle (radians) of the second, tilted workspace of a design study.
STUDY_ROLL = math.radians(15.0)
#: Columns of a design-study row, in order.
STUDY_COLUMNS = (
    "inner_radius",
    "outer_radius",
    "stroke",
    "volume",
    "volume_error",
    "volume_roll15",
    "orientation_fraction",
    "yaw_low_deg",
    "yaw_high_deg",
    "yaw_span_deg",
    "min_tilt_deg",
    "piston_position_error",
    "piston_orientation_error_deg",
    "motor_position_error",
    "motor_orientation_error_deg",
    "dexterity_reset",
    "dexterity_mean",
    "translational_stiffness_reset",
    "rotational_stiffness_reset",
    "translational_stiffness_min",
    "rotational_stiffness_min",
)


def study_design(
    design: Design,
    resolution: int = 24,
    motor_sigma: float = DEFAULT_MOTOR_SIGMA,
    piston_sigma: float = DEFAULT_PISTON_SIGMA,
    leg_radius: float | None = None,
    *,
    stewart: bool = False,
    motor_stiffness: float = DEFAULT_MOTOR_STIFFNESS,
    piston_stiffness: float = DEFAULT_PISTON_STIFFNESS,
    length_unit=DEFAULT_LENGTH_UNIT,
) -> dict:
    """The design-study figures of one design, keyed by ``STUDY_COLUMNS``.

    Workspace volume at orientation 0 (with its error estimate) and at roll
    ``STUDY_ROLL``; at the reset position: the reachable share of all orientations
    (16^3 grid), the yaw range and the smallest of the largest tilts over 36 directions;
    at the reset pose the 1-sigma errors (largest semi-axes) caused by the pistons alone
    and by the motors alone (inf where the Jacobian is singular, NaN for the motors of a
    Stewart platform); dexterity at the reset
    pose and its mean over the reachable grid nodes at orientation 0; the weakest
    translational (N/m) and rotational (N m/rad) stiffness of the unloaded platform at the
    reset pose and the smallest of them over the reachable grid nodes at orientation 0,
    with actuators of ``motor_stiffness`` (N m/rad) and ``piston_stiffness`` (N/m)
    (:func:`hybridpm.analysis.compliance.min_stiffness`; the design's lengths in
    ``length_unit``, mm by default).
    """
    opts = {"leg_radius": leg_radius, "stewart": stewart}
    # Their volumes and nodes are used, not their bounds: most of their time unrefined.
    ws = constant_orientation_workspace(design, resolution=resolution, refine_bounds=False, **opts)
    tilted = constant_orientation_workspace(
        design, (STUDY_ROLL, 0.0, 0.0), resolution, refine_bounds=False, **opts
    )
    ow = orientation_workspace(design, resolution=16, directions=36, **opts)
    reset = design.reset_pose
    errors = []
    for ms, ps in ((0.0, piston_sigma), (motor_sigma, 0.0)):
        if stewart and ps == 0.0:
            errors += [math.nan, math.nan]  # a Stewart platform has no motors
            continue
        try:
            e = error_ellipsoid(design, reset, ms, ps, stewart=stewart)
            errors += [float(e.position_axes[0]), math.degrees(e.orientation_axes[0])]
        except np.linalg.LinAlgError:
            errors += [math.inf, math.inf]
    poses = ws.poses()
    dex = dexterity(design, poses, stewart=stewart) if len(poses) else np.array([np.nan])
    springs = (motor_stiffness, piston_stiffness, length_unit)
    stiffness = [float(v) for v in min_stiffness(design, reset, *springs, stewart=stewart)]
    if len(poses):
        weakest = min_stiffness(design, poses, *springs, stewart=stewart)
        stiffness += [float(np.min(v)) for v in weakest]
    else:
        stiffness += [math.nan, math.nan]
    deg = math.degrees
    yr = ow.yaw_range
    values = [
        design.inner_radius,
        design.outer_radius,
        design.stroke,
        ws.volume,
        ws.volume_error,
        tilted.volume,
        ow.fraction,
        deg(yr.low),
        deg(yr.high),
        deg(yr.high - yr.low),
        deg(float(np.min(ow.max_tilt))),
        *errors,
        float(dexterity(design, reset, stewart=stewart)),
        float(np.mean(dex)),
        *stiffness,
    ]
    return dict(zip(STUDY_COLUMNS, values, strict=True))


def _study_task(design: Design, kwargs: dict) -> dict:
    return study_design(design, **kwargs)


def design_study(
    inner_radii: Sequence[float],
    outer_radii: Sequence[float],
    stroke: float = 2000.0,
    *,
    resolution: int = 24,
    motor_sigma: float = DEFAULT_MOTOR_SIGMA,
    piston_sigma: float = DEFAULT_PISTON_SIGMA,
    leg_radius: float | None = None,
    stewart: bool = False,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: Progress | None = None,
) -> list[dict]:
    """:func:`study_design` over every pair of radii with outer > inner, on an engine.

    Parameters
    ----------
    inner_radii, outer_radii : sequences of float
        Radii to combine; pairs with outer <= inner are skipped; at most
        ``MAX_STUDY_DESIGNS`` pairs.
    resolution : int
        Grid nodes per axis of the workspaces, 4 to ``MAX_RESOLUTION``.
    workers : int, optional
        Worker processes of a local cluster (default: the CPU count); 1 runs in this
        process.  Workers are spawned, so a script that calls this must keep its top-level
        work under ``if __name__ == "__main__":`` (see :mod:`hybridpm.engine`).
    scheduler : str, optional
        Address of an existing dask scheduler to run on instead (not with ``workers``).
    progress : callable(done, total), optional
        Called after each design.

    Returns
    -------
    list of dict
        One row per design, in the order inner radius, then outer radius, whatever the
        engine.
    """
    inner = [float(r) for r in inner_radii]
    outer = [float(r) for r in outer_radii]
    if len(inner) * len(outer) > MAX_STUDY_DESIGNS:
        raise ValueError(
            f"a design study combines at most {MAX_STUDY_DESIGNS:,} pairs of radii, got "
            f"{len(inner)} x {len(outer)}"
        )
    count_arg("resolution", resolution, 4, MAX_RESOLUTION)
    designs = [Design(a, b, stroke) for a in inner for b in outer if b > a]
    if not designs:
        raise ValueError("no pair of radii with outer_radius > inner_radius")
    for design in designs:  # before any worker starts
        actuator_sigmas(design, motor_sigma, piston_sigma, stewart=stewart)
        leg_radius_arg(design, leg_radius)
    kwargs = {
        "resolution": resolution,
        "motor_sigma": motor_sigma,
        "piston_sigma": piston_sigma,
        "leg_radius": leg_radius,
        "stewart": stewart,
    }
    if scheduler is None:
        # No more worker processes than designs: each costs a start-up.
        count = (os.cpu_count() or 1) if workers is None else count_arg("workers", workers, 1)
        workers = min(count, len(designs))
    with Engine(workers=workers, scheduler=scheduler) as engine:
        return engine.map(_study_task, designs, kwargs, progress=progress)
