"""Independent routes for the stiffness tests: finite differences of the closed-form IK,
of the total potential and of the load's potential, with scipy's rotation vectors."""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from hybridpm import inverse_kinematics, leg_joints
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.dynamics import MassProperties
from hybridpm.model.pose import euler_from_matrix, rotation_matrix
from hybridpm.model.units import si_design, si_linear

MM = 1e-3
STIFF = ActuatorStiffness(motor=4e8, piston=1e8)
# Soft actuators: under the loads below the geometric term is a few per cent of K.
SOFT = ActuatorStiffness(motor=[8e5, 6e5, 7e5], piston=[2e5, 3e5, 2.5e5])
TOOL = PlatformLoad.force([400.0, -300.0, -2500.0], [0.25, -0.1, 0.3])
WEIGHT = PlatformLoad.weight(
    MassProperties.uniform(150.0, 1.5, payload=50.0, payload_com=[0.2, 0, 0.1])
)
STEPS = np.array([1e-5] * 6)  # m and rad


# -- independent routes ---------------------------------------------------------------------


def displaced(pose, x, unit=MM):
    """Poses (M, 6) reached from ``pose`` (design unit) by displacements x = (dp m, dphi
    rad) (M, 6): t + dp and exp([dphi]) R (scipy's rotation vector)."""
    x = np.atleast_2d(x)
    R = Rotation.from_rotvec(x[:, 3:]).as_matrix() @ rotation_matrix(pose)
    return np.concatenate([pose[:3] + x[:, :3] / unit, euler_from_matrix(R)], axis=1)


def coordinates(design, poses, unit=MM, stewart=False):
    """Actuator readings (M, 6) in rad and m: the closed-form IK, or the leg lengths."""
    if stewart:
        legs = leg_joints(design, poses)[..., 2][:, [0, 2, 4, 1, 3, 5]]
        return legs * unit
    q = inverse_kinematics(design, poses).copy()
    q[:, 3:] *= unit
    return q


def wrapped(dq):
    out = dq.copy()
    out[:, :3] = (out[:, :3] + np.pi) % (2 * np.pi) - np.pi
    return out


def load_potential(load, poses, unit=MM):
    """-sum f . (t + R p) (M,), J."""
    R = rotation_matrix(poses)
    points = poses[:, None, :3] * unit + np.einsum("nij,mj->nmi", R, load.points)
    return -np.einsum("nmi,mi->n", points, load.forces)


def central_jacobian(fun, h=STEPS):
    """d fun / dx at x = 0 by central differences, fun: (M, 6) -> (M, k)."""
    e = np.diag(h)
    cols = (fun(e) - fun(-e)) / (2 * h[:, None])
    return cols.T


def central_hessian(fun, h=STEPS):
    """Hessian of fun: (M, 6) -> (M,) at x = 0 by central differences."""
    e = np.diag(h)
    i, j = np.meshgrid(range(6), range(6), indexing="ij")
    corners = [(1, 1), (1, -1), (-1, 1), (-1, -1)]
    x = np.concatenate([a * e[i.ravel()] + b * e[j.ravel()] for a, b in corners])
    f = fun(x).reshape(4, 36)
    return ((f[0] - f[1] - f[2] + f[3]) / (4 * h[i.ravel()] * h[j.ravel()])).reshape(6, 6)


def spring_constants(design, pose, actuators, stewart=False):
    lengths = leg_joints(design, pose)[[0, 2, 4, 1, 3, 5], 2] * MM
    return actuators.values(lengths[None], stewart=stewart)[0]


def load_wrench(load, pose):
    """(force, moment about the platform origin) of the forces by virtual work, minus the
    gradient of their potential along (dp, dphi), plus the dead couple."""
    w = -central_jacobian(lambda x: load_potential(load, displaced(pose, x))[:, None])[0]
    return w + np.concatenate([np.zeros(3), load.couple])


def rest_readings(design, pose, actuators, load, stewart=False):
    """Readings q0 whose springs hold ``pose`` in equilibrium under ``load``: q(pose) - s / k
    with the tensions s from virtual work, s = J^T w (J the forward Jacobian by finite
    differences of the IK)."""
    q = coordinates(design, pose[None], stewart=stewart)[0]
    dqdx = central_jacobian(lambda x: coordinates(design, displaced(pose, x), stewart=stewart))
    s = np.linalg.solve(dqdx.T, load_wrench(load, pose))
    return q - s / spring_constants(design, pose, actuators, stewart)


def total_potential(design, pose, actuators, load, q0, stewart=False):
    k = spring_constants(design, pose, actuators, stewart)

    def energy(x):
        poses = displaced(pose, x)
        dq = wrapped(coordinates(design, poses, stewart=stewart) - q0)
        return 0.5 * (k * dq**2).sum(axis=1) + load_potential(load, poses)

    return energy


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def si_twin(design):
    """The design in metres (the house's unit conversion)."""
    return si_design(design, MM)


def si_pose(pose):
    """A pose with its position in metres."""
    return si_linear(pose, MM)


def locked_motion_order(design, pose, twist):
    """How the actuator readings change along ``twist``: the slope of log |dq| against
    log eps (2 when they are locked to first order).  Motor readings count modulo pi: a
    leg on its axis reads theta or theta + pi (the same plane) by the sign of rounding."""
    q = coordinates(design, pose[None])
    dq = []
    for e in (1e-4, 2e-4):
        change = coordinates(design, displaced(pose, e * twist)) - q
        change[:, :3] = (change[:, :3] + np.pi / 2) % np.pi - np.pi / 2
        dq.append(np.abs(change).max())
    return math.log(dq[1] / dq[0]) / math.log(2.0)
