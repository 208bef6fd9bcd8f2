import numpy as np
import pybullet
import pytest

from vic.model import robot as description
from vic.model.arm import build_model


@pytest.fixture(scope="session")
def model():
    return build_model()


@pytest.fixture(scope="session")
def random_configs(model):
    """120 configurations drawn uniformly within the joint limits (seeded)."""
    rng = np.random.default_rng(20261212)
    return rng.uniform(model.lower, model.upper, size=(120, 7))


@pytest.fixture(scope="session")
def bullet():
    """PyBullet's own model of plant/wam7.urdf: (client, robot, tool link index)."""
    client = pybullet.connect(pybullet.DIRECT)
    pybullet.setGravity(*description.GRAVITY, physicsClientId=client)
    robot = pybullet.loadURDF(str(description.URDF_PATH), useFixedBase=True,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    tool = [pybullet.getJointInfo(robot, j, physicsClientId=client)[12]
            for j in range(pybullet.getNumJoints(robot, physicsClientId=client))].index(b"wam_tool")
    yield client, robot, tool
    pybullet.disconnect(client)
