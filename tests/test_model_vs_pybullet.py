"""The CasADi model of the WAM against PyBullet's own kinematics and dynamics of the same URDF."""

import numpy as np
import pybullet

from vic.model import robot as description


def _set(bullet, q):
    client, robot, _ = bullet
    for j, qj in enumerate(q):
        pybullet.resetJointState(robot, j, float(qj), 0.0, physicsClientId=client)


def test_tcp_pose_matches_getlinkstate(model, random_configs, bullet):
    client, robot, tool = bullet
    for q in random_configs:
        _set(bullet, q)
        state = pybullet.getLinkState(robot, tool, computeForwardKinematics=True,
                                      physicsClientId=client)
        pos, quat = (np.array(v).ravel() for v in model.tcp_pose(q))
        xyzw = np.array(state[5])
        ref = np.array([xyzw[3], *xyzw[:3]])
        assert np.allclose(pos, state[4], atol=1e-6)
        assert np.isclose(np.linalg.norm(quat), 1.0, atol=1e-12)
        # The same rotation: Q and -Q agree (double cover).
        assert min(np.abs(quat - ref).max(), np.abs(quat + ref).max()) < 1e-6


def test_link_frames_match_getlinkstate(model, random_configs, bullet):
    # The /tf topic's frames come from this function (vic/logs/recorder.py).
    client, robot, _ = bullet
    index = {pybullet.getJointInfo(robot, j, physicsClientId=client)[12].decode(): j
             for j in range(pybullet.getNumJoints(robot, physicsClientId=client))}
    links = [j.child for j in model.chain.joints]
    assert len(links) == 8 and links[-1] == description.TOOL_LINK
    for q in random_configs[:30]:
        _set(bullet, q)
        frames = np.array(model.link_frames(q))
        assert frames.shape == (7, len(links))
        for name, frame in zip(links, frames.T):
            state = pybullet.getLinkState(robot, index[name], computeForwardKinematics=True,
                                          physicsClientId=client)
            xyzw = np.array(state[5])
            ref = np.array([xyzw[3], *xyzw[:3]])
            assert np.allclose(frame[:3], state[4], atol=1e-6)
            assert min(np.abs(frame[3:] - ref).max(), np.abs(frame[3:] + ref).max()) < 1e-6


def test_jacobian_matches_calculatejacobian(model, random_configs, bullet):
    client, robot, tool = bullet
    for q in random_configs:
        _set(bullet, q)
        lin, ang = pybullet.calculateJacobian(robot, tool, [0.0, 0.0, 0.0], q.tolist(),
                                              [0.0] * 7, [0.0] * 7, physicsClientId=client)
        jac = np.array(model.jacobian(q))
        assert jac.shape == (6, 7)
        assert np.allclose(jac[:3], lin, atol=1e-6)
        assert np.allclose(jac[3:], ang, atol=1e-6)


def test_gravity_matches_inverse_dynamics(model, random_configs, bullet):
    client, robot, _ = bullet
    for q in random_configs:
        ref = pybullet.calculateInverseDynamics(robot, q.tolist(), [0.0] * 7, [0.0] * 7,
                                                physicsClientId=client)
        assert np.allclose(np.array(model.gravity(q)).ravel(), ref, atol=1e-6)


def test_mass_matrix_matches_calculatemassmatrix(model, random_configs, bullet):
    # Shows that PyBullet reads the URDF's inertia tensors (with their rpy) as intended.
    client, robot, _ = bullet
    for q in random_configs[:30]:
        ref = np.array(pybullet.calculateMassMatrix(robot, q.tolist(), physicsClientId=client))
        # Bullet diagonalises each inertia tensor: agreement to a few 1e-10 of the largest entry
        assert np.allclose(np.array(model.mass_matrix(q)), ref, rtol=0, atol=2e-9 * abs(ref).max())


def test_tool_height_at_zero(model):
    pos, quat = model.tcp_pose(np.zeros(7))
    assert np.allclose(np.array(pos).ravel(), [0.0, 0.0, 0.9109], atol=1e-12)
    assert np.allclose(np.array(quat).ravel(), [1.0, 0.0, 0.0, 0.0], atol=1e-12)


def test_wrist_singular_null_space_is_j5_j7_counter_rotation(model, random_configs):
    expected = np.array([0, 0, 0, 0, -1, 0, 1]) / np.sqrt(2)
    for q in [np.array(description.HOME), *random_configs[:20]]:
        q = q.copy()
        q[5] = 0.0
        _, s, vt = np.linalg.svd(np.array(model.jacobian(q)))
        assert s[-1] > 1e-6  # still rank 6: one null direction
        assert abs(abs(vt[-1] @ expected) - 1.0) < 1e-9
    assert np.linalg.svd(np.array(model.jacobian(description.HOME)), compute_uv=False)[-1] > 0.05
