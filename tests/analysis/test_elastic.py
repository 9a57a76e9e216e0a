"""Actuator elasticity and platform loads: validation and the statics module's wrenches."""

import numpy as np
import pytest
from stiffness_routes import (
    MM,
    STIFF,
)
from support import DEFAULT, random_poses

from hybridpm.analysis.compliance import (
    weakest_stiffness,
)
from hybridpm.analysis.elastic import ActuatorStiffness, PlatformLoad
from hybridpm.analysis.stiffness import stiffness_matrix
from hybridpm.analysis.stiffness_views import (
    stiffness_readout,
)
from hybridpm.dynamics import MassProperties
from hybridpm.dynamics.statics import gravity_wrench
from hybridpm.dynamics.statics import load_wrench as statics_load_wrench
from hybridpm.model.pose import rotation_matrix

# -- bad input ---------------------------------------------------------------------------------


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="motor stiffness"):
        ActuatorStiffness(motor=-1.0, piston=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        ActuatorStiffness(motor=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        ActuatorStiffness(motor=1.0, piston=1.0, piston_rigidity=1.0)
    with pytest.raises(ValueError, match="piston"):
        ActuatorStiffness(motor=1.0, piston=[1.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="pair up"):
        PlatformLoad(forces=[[1, 2, 3]], points=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="couple"):
        PlatformLoad(couple=(1.0, 2.0))
    with pytest.raises(ValueError, match="conservative"):
        weakest_stiffness(DEFAULT, DEFAULT.reset_pose, STIFF, PlatformLoad(couple=(1, 0, 0)))
    with pytest.raises(ValueError, match="poses"):
        stiffness_matrix(DEFAULT, np.zeros(5), STIFF)
    with pytest.raises(ValueError, match="pose"):
        stiffness_readout(DEFAULT, np.zeros((2, 6)), STIFF)


def test_platform_loads_have_the_wrenches_of_the_statics_module():
    poses = random_poses(DEFAULT, 5, seed=21)
    R = rotation_matrix(poses)
    mass = MassProperties.uniform(120.0, 1.5, payload=30.0, payload_com=[0.1, -0.2, 0.3])
    np.testing.assert_allclose(PlatformLoad.weight(mass).wrench(R), gravity_wrench(mass, poses))
    force, point = np.array([10.0, -20.0, 30.0]), np.array([100.0, 50.0, 300.0])
    tool = PlatformLoad.force(force, point * MM) + PlatformLoad(couple=(1.0, 2.0, 3.0))
    expected = statics_load_wrench(poses, force, point, moment=(1.0, 2.0, 3.0))
    np.testing.assert_allclose(tool.wrench(R), expected, atol=1e-12)
    assert PlatformLoad.weight(MassProperties()).is_zero and not tool.conservative
