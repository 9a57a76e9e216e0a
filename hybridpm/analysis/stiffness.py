"""The stiffness matrix of the platform held by elastic actuators (SI).

Every actuator is a linear spring on its own coordinate (:mod:`.elastic`); joints are ideal.
Small platform displacements are x = (dp, dphi): the translation of the platform-frame
origin and the rotation vector of R_new R_old^T, both in the base frame, in m and rad.
The design and poses are converted from ``length_unit`` (metres per design unit, mm by
default).

With q(x) the actuator coordinates (the closed-form inverse kinematics) the springs store
U_s = sum k_i (q_i - q0_i)^2 / 2, and forces f_j at platform points p_j have the potential
U_l = -sum f_j . (t + R p_j).  The tangent stiffness K = -dW/dx (W the total wrench on the
platform, moment about its origin, in the base frame) is, with A = dq/dx, the spring
tensions s_i = k_i (q_i - q0_i) and r = R p,

    K = A^T diag(k) A + sum_i s_i d^2 q_i/dx^2 - [[0, 0], [0, [A^T s]x / 2]] + K_load,
    K_load = [[0, 0], [0, sum_j ((f_j . r_j) I - r_j f_j^T)]].

At an equilibrium A^T s equals the load wrench w, and K is the Hessian of U_s + U_l: it is
symmetric.  A dead couple c has no potential and leaves the skew part -[c]x / 2 in the
rotation block (``docs/stiffness.md`` derives both).
"""

from __future__ import annotations

import numpy as np

from ..model.design import Design
from ..model.pose import as_batch, rotation_matrix
from ..model.units import DEFAULT_LENGTH_UNIT, si_design, si_linear
from ..parallel import for_chunks
from .elastic import ActuatorStiffness, PlatformLoad
from .stiffness_kernel import ElasticLegs, gram, spd_solve, tangent_stiffness

#: Poses per chunk of the batched kernels (keeps their temporaries in cache).
CHUNK = 2048
#: Batches above this many poses go in at least two chunks: the threads of
#: :func:`hybridpm.parallel.for_chunks` then use both cores and hold BLAS to one thread,
#: whose own threads make the small products of one chunk many times slower on a busy
#: machine.
SPLIT_ABOVE = 128


def preload(legs: ElasticLegs, k: np.ndarray, wrench: np.ndarray):
    """Spring tensions s (6, n) that balance ``wrench`` (6, n), A^T s = w, with the
    determinant of K_0 = A^T diag(k) A (n,) and K_0 itself (6, 6, n).

    s = k A K_0^-1 w (one SPD solve).  The actuators' holding efforts are -s
    (:func:`hybridpm.dynamics.holding_efforts`).
    """
    unloaded = gram(legs.rows, k)
    y, det = spd_solve(unloaded, wrench)
    return k * (legs.rows * y[:, None]).sum(axis=0), det, unloaded


def equilibrium_stiffness(
    legs: ElasticLegs, k: np.ndarray, load: PlatformLoad | None, R: np.ndarray, length: float
) -> np.ndarray:
    """K (6, 6, n) at poses that are equilibria under ``load`` (None: unloaded);
    ``k`` (6, n) the spring constants, ``R`` (n, 3, 3) the rotations, ``length`` the
    characteristic length (m).  NaN under a load at a first-kind or combined singularity,
    where the tensions that hold the load are not unique."""
    if load is None or load.is_zero:
        return gram(legs.rows, k)
    tension, det, unloaded = preload(legs, k, load.wrench(R).T)
    K = tangent_stiffness(legs, k, tension, load, R, unloaded)
    K[..., legs.first_kind(k, det, length)] = np.nan
    return K


def stiffness_matrix(
    design: Design,
    poses,
    actuators: ActuatorStiffness,
    load: PlatformLoad | None = None,
    length_unit=DEFAULT_LENGTH_UNIT,
    *,
    stewart: bool = False,
) -> np.ndarray:
    """Stiffness matrices K of the platform at equilibrium poses, SI.

    Parameters
    ----------
    design : Design
    poses : array (6,) or (N, 6)
        Equilibrium poses (design length unit, radians): under ``load`` the actuators' rest
        positions are those that hold the platform exactly there.
    actuators : ActuatorStiffness
    load : PlatformLoad, optional
        None: unloaded, K = A^T diag(k) A.  Otherwise the actuators carry the tensions s
        with A^T s = w that balance the load (their holding efforts are -s), which adds the
        geometric term and the load's own term.
    length_unit : metres per design unit or a unit name (default mm)
    stewart : bool
        The Stewart counterpart: six pistons on the same anchors, each leg with the piston
        stiffness of its branch.

    Returns
    -------
    array (6, 6) or (N, 6, 6)
        Rows and columns (dp_x, dp_y, dp_z, dphi_x, dphi_y, dphi_z): blocks in N/m, N/rad
        and N m/rad.  Symmetric unless the load holds a dead couple.  Huge or infinite where
        a motor leg lies on its axis (second-kind singularity: infinitely stiff there); NaN
        under a load at a first-kind singularity (no unique tensions hold the load).
    """
    arr, single = as_batch(poses, 6)
    out = np.empty((len(arr), 6, 6))

    def work(rows: slice, K: np.ndarray, legs: ElasticLegs) -> None:
        out[rows] = K.transpose(2, 0, 1)

    over_chunks(design, arr, actuators, load, length_unit, stewart, work)
    return out[0] if single else out


def over_chunks(design, poses, actuators, load, length_unit, stewart, work) -> None:
    """Call ``work(rows, K, legs)`` with the equilibrium stiffness K (6, 6, n) and the
    :class:`ElasticLegs` of every chunk of poses (N, 6) (design unit), over every core;
    see :func:`stiffness_matrix`."""
    ds, ps = si_design(design, length_unit), si_linear(poses, length_unit)
    length = ds.characteristic_length

    def chunk(rows: slice) -> None:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            R = rotation_matrix(ps[rows])
            legs = ElasticLegs(ds, ps[rows, :3], R, stewart=stewart)
            k = actuators.values(legs.length.T, stewart=stewart).T
            work(rows, equilibrium_stiffness(legs, k, load, R, length), legs)

    n = len(ps)
    for_chunks(chunk, n, CHUNK if n <= SPLIT_ABOVE else min(CHUNK, -(-n // 2)))


def equal_motor_stiffness(
    design: Design, piston_stiffness: float, length_unit=DEFAULT_LENGTH_UNIT
) -> float:
    """Motor stiffness (N m/rad) that makes a motor leg as stiff at its anchor as a piston
    of ``piston_stiffness`` (N/m) along its leg, at the reset pose.

    A motor of torsional stiffness k_theta resists a force at its anchor along the leg
    plane's normal n like a spring k_theta / rho^2 (rho the anchor's distance from the
    motor axis), so k_theta = k_p rho^2, averaged over the three motors (rho = the stroke
    in the thesis design).
    """
    ds = si_design(design, length_unit)
    reset = si_linear(design.reset_pose[None], length_unit)
    legs = ElasticLegs(ds, reset[:, :3], rotation_matrix(reset))
    return float(piston_stiffness * np.mean(legs.rho[:, 0] ** 2))
