"""The MuJoCo model: it loads alone, reads like hybridpm, closes like hybridpm's forward
kinematics, carries the mass properties, and needs hybridpm's Newton-Euler efforts."""

import mujoco
import numpy as np
import pytest
from support import DEFAULT, perturbed, random_poses

from hybridpm import forward_kinematics, inverse_kinematics
from hybridpm.dynamics.inverse import inverse_dynamics
from hybridpm.dynamics.massprops import LegBody, MassProperties, RigidBody
from hybridpm.dynamics.mjcf import STAND_IN_FRACTION, build_model, load_model
from hybridpm.kinematics import trajectory as tr

PERTURBED = perturbed(DEFAULT, 3)
MASS = MassProperties.uniform(100.0, 1.5, payload=20.0, payload_com=(0.1, -0.05, 0.2))
# Leg bodies that need no stand-ins, a motor rotor and a tilted gravity.
HEAVY = MassProperties(
    platform=RigidBody.triangular_plate(150.0, 1.5),
    payload=RigidBody(30.0, np.array([0.1, 0.0, 0.25]), np.diag([1.0, 2.0, 1.5])),
    motor_inertia=np.array([0.8, 0.6, 0.7]),
    gravity=np.array([0.4, -0.3, -9.81]),
    cylinder=LegBody.tube(12.0, 1.2, 0.06, 0.6),
    rod=LegBody.tube(6.0, 1.2, 0.04, 0.5),
)
SI = np.array([1.0] * 3 + [1e-3] * 3)


@pytest.fixture(scope="module", params=["default", "perturbed"])
def machine(request):
    design = DEFAULT if request.param == "default" else PERTURBED
    return design, build_model(design, MASS)


def test_the_file_loads_alone_with_its_names(tmp_path):
    path = tmp_path / "machine.xml"
    build_model(DEFAULT, MASS, max_torque=500.0, max_force=[1e3, 2e3, 3e3]).write(path)
    model = load_model(path)  # plain MjModel.from_xml_path, nothing beside the file
    names = [model.actuator(k).name for k in range(model.nu)]
    assert names == ["motor1", "motor2", "motor3", "piston1", "piston2", "piston3"]
    assert model.body("platform").id > 0 and model.nmesh > 0
    np.testing.assert_allclose(model.actuator_forcerange[:3], [[-500.0, 500.0]] * 3)
    np.testing.assert_allclose(model.actuator_ctrlrange[3:, 1], [1e3, 2e3, 3e3])
    # SI: the platform sits at the stroke in metres.
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.xpos[model.body("platform").id], [0.0, 0.0, 2.0])


def test_qpos0_is_the_reset_pose_and_the_actuated_joints_read_actuator_values(machine):
    design, m = machine
    data = mujoco.MjData(m.model)
    mujoco.mj_forward(m.model, data)
    np.testing.assert_allclose(m.pose(data), design.reset_pose, atol=1e-12)
    expected = inverse_kinematics(design, design.reset_pose) * SI
    np.testing.assert_allclose(m.model.qpos0[m.actuated_qpos], expected, atol=1e-12)
    np.testing.assert_allclose(data.actuator_length, expected, atol=1e-12)


def test_the_chains_close_on_the_anchors_at_hybridpm_joint_values(machine):
    design, m = machine
    data = mujoco.MjData(m.model)
    for pose in random_poses(design, 20, seed=4):
        data.qpos[:] = m.qpos(pose)
        mujoco.mj_forward(m.model, data)
        # MuJoCo's own residuals of the six spherical joints.
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert np.abs(data.efc_pos[rows]).max() < 1e-12
        np.testing.assert_allclose(m.pose(data), pose, atol=1e-9)
        np.testing.assert_allclose(
            data.actuator_length, inverse_kinematics(design, pose) * SI, atol=1e-12
        )


def _assemble(m, data, actuators_si):
    """The platform pose where the chains close with the actuated joints held: Newton on
    MuJoCo's equality residuals over the 18 other degrees of freedom, from the reset pose."""
    model = m.model
    data.qpos[:] = model.qpos0
    data.qpos[m.actuated_qpos] = actuators_si
    free = np.setdiff1d(np.arange(model.nv), m.actuated_dofs)
    for _ in range(30):
        mujoco.mj_fwdPosition(model, data)
        rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        residual = data.efc_pos[rows]
        if np.abs(residual).max() < 1e-14:
            break
        step = np.zeros(model.nv)
        jac = data.efc_J.reshape(-1, model.nv)[rows][:, free]
        step[free] = -np.linalg.solve(jac, residual)
        mujoco.mj_integratePos(model, data.qpos, step, 1.0)
    return m.pose(data)


def test_held_actuators_close_on_hybridpm_forward_kinematics(machine):
    design, m = machine
    data = mujoco.MjData(m.model)
    poses = random_poses(design, 12, seed=7)
    actuators = inverse_kinematics(design, poses)
    fk = forward_kinematics(design, actuators)
    assert np.all(fk.converged)
    for act, expected in zip(actuators, fk.pose, strict=True):
        pose = _assemble(m, data, act * SI)
        # 1e-6 of the radii, on positions and on the anchors' travel by rotation.
        assert np.abs(pose[:3] - expected[:3]).max() < 1e-6 * design.outer_radius
        assert np.abs(pose[3:] - expected[3:]).max() < 1e-6


def test_the_model_carries_the_mass_properties():
    m = build_model(PERTURBED, HEAVY)
    model = m.model
    assert not m.stand_in and m.massprops is HEAVY
    body = m.platform_body
    moving = HEAVY.moving
    assert model.body_mass[body] == pytest.approx(moving.mass, rel=1e-12)
    np.testing.assert_allclose(model.body_ipos[body], moving.com, atol=1e-12)
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, model.body_iquat[body])
    rot = rot.reshape(3, 3)
    inertia = rot @ np.diag(model.body_inertia[body]) @ rot.T
    np.testing.assert_allclose(inertia, moving.inertia, atol=1e-9 * np.abs(moving.inertia).max())
    legs = 6 * (HEAVY.cylinder.mass + HEAVY.rod.mass)
    assert mujoco.mj_getTotalmass(model) == pytest.approx(moving.mass + legs, rel=1e-12)
    np.testing.assert_allclose(model.dof_armature[m.actuated_dofs[:3]], HEAVY.motor_inertia)
    np.testing.assert_allclose(model.opt.gravity, HEAVY.gravity)


def test_massless_legs_become_light_stand_ins():
    m = build_model(DEFAULT, MASS)
    assert m.stand_in
    for part in (m.massprops.cylinder, m.massprops.rod):
        assert part.mass == pytest.approx(STAND_IN_FRACTION * MASS.moving.mass)
    assert m.massprops.platform is MASS.platform


def _mujoco_efforts(m, traj, scale=1e-3):
    """Efforts MuJoCo needs along ``traj``: its inverse dynamics without the equalities,
    solved for the six actuator efforts and the 18 spherical-joint forces."""
    model = m.model
    data = mujoco.MjData(model)
    nv = model.nv
    free = np.arange(model.joint("platform").dofadr[0], model.joint("platform").dofadr[0] + 6)
    legs = np.setdiff1d(np.arange(nv), free)
    select = np.zeros((nv, 6))
    select[m.actuated_dofs, np.arange(6)] = 1.0
    balls = [model.site(f"leg{v}_ball") for v in range(1, 7)]
    anchors = [model.site(f"leg{v}_anchor") for v in range(1, 7)]
    out = []
    for pose, twist, rate in zip(traj.poses, traj.twists, traj.twist_rates, strict=True):
        m.set_state(data, pose, twist)
        jac = m.equality_jacobian(data)
        # J qacc + Jdot qvel = 0 keeps the chains closed; Jdot qvel from MuJoCo's Jacobian
        # derivatives at the two sites of every spherical joint.
        bias = np.zeros(18)
        for v in range(6):
            a, b = np.zeros((3, nv)), np.zeros((3, nv))
            mujoco.mj_jacDot(model, data, a, None, data.site_xpos[balls[v].id], balls[v].bodyid[0])
            mujoco.mj_jacDot(
                model, data, b, None, data.site_xpos[anchors[v].id], anchors[v].bodyid[0]
            )
            bias[3 * v : 3 * v + 3] = (a - b) @ data.qvel
        qacc = np.zeros(nv)
        qacc[free[:3]] = rate[:3] * scale
        qacc[free[3:]] = data.xmat[m.platform_body].reshape(3, 3).T @ rate[3:]
        qacc[legs] = np.linalg.solve(jac[:, legs], -bias - jac[:, free] @ qacc[free])
        data.qacc[:] = qacc
        flags = model.opt.disableflags
        model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        mujoco.mj_inverse(model, data)
        model.opt.disableflags = flags
        solution = np.linalg.solve(np.hstack([select, jac.T]), data.qfrc_inverse)
        out.append(solution[:6])
    return np.array(out)


@pytest.mark.parametrize("design", [DEFAULT, PERTURBED], ids=["default", "perturbed"])
@pytest.mark.parametrize("massprops", [HEAVY, MASS], ids=["leg-bodies", "thesis-legs"])
def test_mujoco_needs_the_newton_euler_efforts(design, massprops):
    goal = design.reset_pose + np.array([150.0, -100.0, 200.0, 0.1, -0.05, 0.2])
    traj = tr.quintic(design.reset_pose, goal, 1.0, 15)
    m = build_model(design, massprops)
    needed = _mujoco_efforts(m, traj)
    hybrid = inverse_dynamics(design, m.massprops, traj).efforts
    # Rounding: the two agree to about 1e-14 of the peaks.
    assert np.max(np.abs(needed - hybrid) / np.abs(hybrid).max(axis=0)) < 1e-9


def test_the_stand_ins_change_thesis_efforts_by_under_a_percent():
    goal = DEFAULT.reset_pose + np.array([150.0, -100.0, 200.0, 0.1, -0.05, 0.2])
    traj = tr.quintic(DEFAULT.reset_pose, goal, 1.0, 101)
    m = build_model(DEFAULT, MASS)
    thesis = inverse_dynamics(DEFAULT, MASS, traj).efforts
    model = inverse_dynamics(DEFAULT, m.massprops, traj).efforts
    change = np.abs(model - thesis).max(axis=0) / np.abs(thesis).max(axis=0)
    assert change.max() < 10 * STAND_IN_FRACTION


@pytest.mark.parametrize(
    ("massprops", "options", "message"),
    [
        (MassProperties.uniform(100.0, 1.5, rod_mass=2.0), {}, "rod_mass must be zero"),
        (MassProperties.uniform(0.0, 1.5), {}, "need a positive mass"),
        (MASS, {"max_torque": -1.0}, "max_torque must be positive"),
        (MASS, {"max_force": [1.0, 2.0]}, "max_force must be one number or three"),
        (MASS, {"timestep": 0.0}, "timestep must be positive"),
        # A point payload alone: a platform without rotational inertia.
        (MassProperties.uniform(0.0, 1.5, payload=10.0), {}, "MuJoCo cannot compile the model"),
    ],
)
def test_bad_models_are_refused_in_one_line(massprops, options, message):
    with pytest.raises(ValueError, match=message) as info:
        build_model(DEFAULT, massprops, **options)
    assert "\n" not in str(info.value)


def test_a_file_that_does_not_load_says_why(tmp_path):
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body><joint type='hinge'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="MuJoCo cannot load .*broken.xml: .*mass") as info:
        load_model(broken)
    assert "\n" not in str(info.value)
    with pytest.raises(ValueError, match="MuJoCo cannot load"):
        load_model(tmp_path / "missing.xml")
