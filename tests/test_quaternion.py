"""H(Q) of Eq. (30) and the quaternion helpers, against finite differences and numpy."""

import casadi as ca
import numpy as np

from vic.model.quaternion import (exact, joint_turn, quat_from_axis_angle, quat_from_rpy,
                                  quat_multiply, rotation_from_axis_angle, rotation_from_quat,
                                  rotation_from_rpy)


def _np(x):
    return np.array(ca.DM(x)).squeeze()


def _rotation_np(axis, angle):
    """Rotation matrix by the matrix exponential of the skew matrix, written out here."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    out, term = np.eye(3), np.eye(3)
    for n in range(1, 40):
        term = term @ (k * angle) / n
        out = out + term
    return out


def test_omega_equals_two_h_dq_dt_for_a_rotating_quaternion(model):
    rng = np.random.default_rng(3)
    for _ in range(50):
        omega = rng.normal(size=3)  # rad/s, base frame
        speed = np.linalg.norm(omega)
        q0 = rng.normal(size=4)
        q0 /= np.linalg.norm(q0)

        def quat_at(t):
            # Constant base-frame angular velocity: Q(t) = exp(omega t / 2) * Q0.
            return _np(quat_multiply(quat_from_axis_angle(omega / speed, speed * t), q0))

        t, h = rng.uniform(0, 2), 1e-6
        dq_dt = (quat_at(t + h) - quat_at(t - h)) / (2 * h)
        assert np.allclose(2 * np.array(model.quat_rate(quat_at(t))) @ dq_dt, omega, atol=1e-8)


def test_h_is_orthogonal_to_q(model):
    quat = np.array([0.3, -0.5, 0.1, 0.8])
    quat /= np.linalg.norm(quat)
    h = np.array(model.quat_rate(quat))
    assert np.allclose(h @ quat, 0.0, atol=1e-15)
    assert np.allclose(h @ h.T, np.eye(3), atol=1e-15)


def test_rotations_agree_with_the_matrix_exponential():
    rng = np.random.default_rng(5)
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = rng.uniform(-np.pi, np.pi)
        ref = _rotation_np(axis, angle)
        assert np.allclose(_np(rotation_from_axis_angle(axis, angle)), ref, atol=1e-12)
        assert np.allclose(_np(rotation_from_quat(quat_from_axis_angle(axis, angle))), ref,
                           atol=1e-12)


def test_rpy_is_urdf_fixed_axis_order():
    roll, pitch, yaw = 0.3, -0.7, 1.9
    ref = _rotation_np([0, 0, 1], yaw) @ _rotation_np([0, 1, 0], pitch) @ _rotation_np([1, 0, 0], roll)
    assert np.allclose(_np(rotation_from_quat(quat_from_rpy(np.array([roll, pitch, yaw])))), ref,
                       atol=1e-12)


def test_a_joint_turn_from_half_angles_is_the_rotation_and_quaternion_of_its_angle():
    rng = np.random.default_rng(7)
    axes = [np.eye(3)[i] * sign for i in range(3) for sign in (1, -1)]
    axes += [v / np.linalg.norm(v) for v in rng.normal(size=(6, 3))]
    for axis in axes:
        for angle in rng.uniform(-2 * np.pi, 2 * np.pi, 5):
            rot, quat = joint_turn(axis, angle)
            assert np.allclose(_np(rot), _rotation_np(axis, angle), atol=1e-14)
            assert np.allclose(_np(quat), _np(quat_from_axis_angle(axis, angle)), atol=1e-15)
    # about z, symbolically: the textbook matrix, one cosine and one sine of q / 2
    q = ca.SX.sym("q")
    rot, _ = joint_turn(np.array([0.0, 0.0, 1.0]), q)
    assert [str(rot[i, j]) for i, j in ((2, 2), (0, 2), (2, 0))] == ["1", "0", "0"]
    f = ca.Function("turn", [q], [rot])
    ops = [f.instruction_id(k) for k in range(f.n_instructions())]
    assert ops.count(ca.OP_SIN) == 1 and ops.count(ca.OP_COS) == 1


def test_a_fixed_frames_round_off_is_made_exact():
    rot = _np(rotation_from_rpy(np.array([-np.pi / 2, 0.0, np.pi / 2])))
    assert set(np.unique(rot)) <= {-1.0, 0.0, 1.0}
    assert np.array_equal(rot, np.array([[0, 0, -1], [1, 0, 0], [0, -1, 0]]))
    assert np.array_equal(_np(exact([1e-13, 1 - 1e-13, -1 + 1e-13, 0.5, 1e-11])),
                          [0, 1, -1, 0.5, 1e-11])
