"""The arm's inverse dynamics (vic.model.dynamics, recursive Newton-Euler) against PyBullet's
calculateInverseDynamics on random states of each shipped robot, and against the model's own
mass matrix (composite rigid bodies): M(q) ddq + bias(q, dq) = tau."""

import numpy as np
import pybullet
import pytest

from vic.model.arm import model_of
from vic.model.dynamics import functions
from vic.model.robot import GRAVITY
from vic.model.robots import SHIPPED


@pytest.fixture(scope="module", params=sorted(SHIPPED))
def robot(request):
    robot = SHIPPED[request.param]
    client = pybullet.connect(pybullet.DIRECT)
    pybullet.setGravity(*GRAVITY, physicsClientId=client)
    body = pybullet.loadURDF(str(robot.urdf), useFixedBase=True,
                             flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    model = model_of(robot)
    yield model, functions(model.chain, model.mass_matrix), client, body
    pybullet.disconnect(client)


def _states(model, count=40, seed=20261217):
    rng = np.random.default_rng(seed)
    n = len(model.lower)
    return [(rng.uniform(model.lower, model.upper), rng.uniform(-3, 3, n), rng.uniform(-10, 10, n))
            for _ in range(count)]


def test_inverse_dynamics_is_pybullets(robot):
    model, f, client, body = robot
    for q, dq, ddq in _states(model):
        ref = pybullet.calculateInverseDynamics(body, q.tolist(), dq.tolist(), ddq.tolist(),
                                                physicsClientId=client)
        tau = np.array(f["inverse_dynamics"](q, dq, ddq)).ravel()
        assert np.allclose(tau, ref, rtol=1e-9, atol=1e-7)


def test_mass_matrix_and_bias_make_the_inverse_dynamics(robot):
    model, f, _, _ = robot
    for q, dq, ddq in _states(model, count=10):
        split = np.array(f["mass_matrix"](q)) @ ddq + np.array(f["bias"](q, dq)).ravel()
        assert np.allclose(split, np.array(f["inverse_dynamics"](q, dq, ddq)).ravel(),
                           rtol=1e-12, atol=1e-9)
    # at rest the bias is the gravity torque the controller compensates
    q = _states(model, count=1)[0][0]
    zero = np.zeros(len(q))
    assert np.allclose(np.array(f["bias"](q, zero)), np.array(model.gravity(q)), atol=1e-10)
