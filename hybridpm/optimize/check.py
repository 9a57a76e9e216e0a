"""A design checked against a task pose by pose with the ordinary core functions.

This is the reference of the optimiser: the objectives' reference values
(:mod:`.objectives`), the requirements and the re-check of every design the search
returns.  Each measure is computed on first use and kept.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.accuracy import ErrorEllipsoid, error_ellipsoid
from ..analysis.compliance import min_stiffness
from ..analysis.limits import LimitReport, check_limits
from ..analysis.reachable import reachable_mask
from ..analysis.workspace import constant_orientation_workspace
from ..dynamics.inverse import inverse_dynamics
from ..dynamics.newton_euler import newton_euler
from ..kinematics.jacobian import conditioning
from ..model.design import Design
from ..model.units import length_scale

if TYPE_CHECKING:
    from .task import Task

#: The requirements in the order they are checked (a design that fails reachability is not
#: checked further): names as in the task file's ``requirements``.
REQUIREMENTS = (
    "reachability",
    "min_conditioning",
    "max_torque",
    "max_force",
    "max_motor_speed",
    "max_piston_speed",
    "min_stiffness",
)


class DesignCheck:
    """The measures of one design over every task pose, by the core functions.

    Attributes (computed on first use)
    ----------
    reachable : (N,) bool
        Every actuator and joint limit (with the task's margins) and no leg interference.
    inverse_condition : (N,)
        :func:`hybridpm.kinematics.jacobian.conditioning` at every pose.
    efforts, rates : (N, 6)
        Motor torques (N m) and piston forces (N), actuator speeds (rad/s, m/s): along the
        task's motions by :func:`hybridpm.dynamics.inverse_dynamics`, at rest (holding
        efforts, zero speeds) at every other pose.
    ellipsoid : ErrorEllipsoid
        :func:`hybridpm.analysis.accuracy.error_ellipsoid` at every pose.
    translational_stiffness : (N,)
        The weakest translational stiffness (N/m) of the unloaded platform held by the
        task's actuator springs (:func:`hybridpm.analysis.compliance.min_stiffness`), 0
        at a singular pose.
    volume : float
        Constant-orientation workspace volume (m^3) at the task's orientation.
    """

    def __init__(self, design: Design, task: Task):
        self.design, self.task = design, task

    @cached_property
    def reachable(self) -> np.ndarray:
        req = self.task.requirements
        checked = req.checked_design(self.design)
        return np.atleast_1d(reachable_mask(checked, self.task.poses, self._leg_radius))

    @property
    def _leg_radius(self) -> float | None:
        return self.task.requirements.leg_radius

    def limits(self) -> LimitReport:
        """Every violated limit by name (:func:`hybridpm.analysis.limits.check_limits`)."""
        checked = self.task.requirements.checked_design(self.design)
        return check_limits(checked, self.task.poses, self._leg_radius)

    @cached_property
    def inverse_condition(self) -> np.ndarray:
        return np.atleast_1d(conditioning(self.design, self.task.poses)[0])

    @cached_property
    def _dynamics(self) -> tuple[np.ndarray, np.ndarray]:
        task = self.task
        n = len(task.poses)
        massprops = task.load.massprops(self.design)
        efforts, rates = np.empty((n, 6)), np.zeros((n, 6))
        at_rest = np.ones(n, dtype=bool)
        for motion in task.motions:
            rows = slice(motion.start, motion.start + len(motion.trajectory))
            result = inverse_dynamics(self.design, massprops, motion.trajectory, length_scale("mm"))
            efforts[rows], rates[rows] = result.efforts, result.rates
            at_rest[rows] = False
        if at_rest.any():
            still = np.zeros((int(at_rest.sum()), 6))
            efforts[at_rest] = newton_euler(
                self.design, massprops, task.poses[at_rest], still, still, length_scale("mm")
            )
        return efforts, rates

    @property
    def efforts(self) -> np.ndarray:
        return self._dynamics[0]

    @property
    def rates(self) -> np.ndarray:
        return self._dynamics[1]

    @cached_property
    def ellipsoid(self) -> ErrorEllipsoid:
        task = self.task
        return error_ellipsoid(self.design, task.poses, task.motor_sigma, task.piston_sigma)

    @cached_property
    def translational_stiffness(self) -> np.ndarray:
        task = self.task
        weakest = min_stiffness(
            self.design,
            task.poses,
            task.motor_stiffness,
            task.piston_stiffness,
            length_scale("mm"),
        )[0]
        # NaN at a second-kind singularity (K infinite along the motor leg, the motor
        # free): no stiffness to count on there, the worst value.
        return np.nan_to_num(np.atleast_1d(weakest), nan=0.0)

    @cached_property
    def volume(self) -> float:
        task = self.task
        ws = constant_orientation_workspace(
            self.design,
            task.volume_orientation,
            task.volume_resolution,
            leg_radius=self._leg_radius,
        )
        return ws.volume * length_scale("mm") ** 3

    def violations(self) -> dict:
        """Requirement name -> how far it is missed (0 when met), in the order of
        ``REQUIREMENTS``; a design that fails reachability is not checked further.

        Reachability: the share of unreachable task poses; the others: the shortfall
        relative to the required value (e.g. (rating - peak) / rating).
        """
        out = dict.fromkeys(REQUIREMENTS, 0.0)
        out["reachability"] = float(np.mean(~self.reachable))
        if out["reachability"] > 0:
            return out
        req = self.task.requirements
        if req.min_conditioning > 0:
            worst = float(np.min(self.inverse_condition))
            out["min_conditioning"] = max(0.0, 1.0 - worst / req.min_conditioning)
        for name, values, limit in (
            ("max_torque", lambda: self.efforts[:, :3], req.max_torque),
            ("max_force", lambda: self.efforts[:, 3:], req.max_force),
            ("max_motor_speed", lambda: self.rates[:, :3], req.max_motor_speed),
            ("max_piston_speed", lambda: self.rates[:, 3:], req.max_piston_speed),
        ):
            if math.isfinite(limit):
                out[name] = max(0.0, float(np.max(np.abs(values()))) / limit - 1.0)
        if req.min_stiffness > 0:
            worst = float(np.min(self.translational_stiffness)) * length_scale("mm")
            out["min_stiffness"] = max(0.0, 1.0 - worst / req.min_stiffness)
        return out
