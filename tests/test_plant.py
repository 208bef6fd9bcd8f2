"""The PyBullet WAM: torque control, saturation, limits, pushes, obstacles, determinism."""

import numpy as np
import pybullet
import pytest

from vic.model import robot as description
from vic.plant.arm import ArmPlant


@pytest.fixture
def wam():
    with ArmPlant() as w:
        yield w


def _gravity(model, q):
    return np.array(model.gravity(q)).ravel()


def test_gravity_compensation_holds_home_for_five_seconds(wam, model):
    q0, _ = wam.state()
    assert np.array_equal(q0, description.HOME)
    for _ in range(5000):
        q, _ = wam.state()
        report = wam.step(_gravity(model, q))
        assert not report.saturated.any()
    q, dq = wam.state()
    assert wam.time == pytest.approx(5.0)
    assert np.abs(q - q0).max() < 1e-6
    assert np.abs(dq).max() < 1e-5


def test_without_compensation_the_arm_falls(wam):
    q0, _ = wam.state()
    for _ in range(200):
        wam.step(np.zeros(7))
    assert np.abs(wam.state()[0] - q0).max() > 1e-2


def test_torque_is_clipped_at_the_peak_torques_and_reported(wam):
    peak = np.array([82.1, 109.5, 65.2, 31.2, 12.4, 12.4, 2.2])
    assert np.array_equal(wam.peak_torque, peak)
    command = np.array([100.0, -5.0, 0.0, -40.0, 12.4, -13.0, 2.0])
    report = wam.step(command)
    assert np.array_equal(report.tau, [82.1, -5.0, 0.0, -31.2, 12.4, -12.4, 2.0])
    assert report.saturated.tolist() == [True, False, False, True, False, True, False]
    assert wam.saturation_count == 1
    wam.step(np.zeros(7))
    assert wam.saturation_count == 1


def test_a_joint_driven_into_its_limit_stops_there(model):
    # J4 pushed at its peak torque towards its 3.1 rad upper limit from 0.1 rad away.
    with ArmPlant(q0=(0, 0, 0, 3.0, 0, 0, 0)) as wam:
        highest = 0.0
        for _ in range(1500):
            q, _ = wam.state()
            tau = _gravity(model, q)
            tau[3] = 1e3
            report = wam.step(tau)
            highest = max(highest, wam.state()[0][3])
        q, dq = wam.state()
        assert report.saturated[3] and report.at_limit[3]
        assert highest < wam.upper[3] + 0.01  # a few mrad of overshoot on impact
        assert q[3] == pytest.approx(wam.upper[3], abs=1e-6)
        assert abs(dq[3]) < 1e-6


def test_joint_damping_is_an_explicit_viscous_torque(model):
    dq0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    energies = {}
    for damping in (0.0, 0.05):
        with ArmPlant(q0=(0, 0, 0, 1.0, 0, 0.5, 0), joint_damping=damping) as wam:
            wam.set_state((0, 0, 0, 1.0, 0, 0.5, 0), dq0)
            for _ in range(500):
                q, _ = wam.state()
                wam.step(_gravity(model, q))
            q, dq = wam.state()
            energies[damping] = 0.5 * dq @ np.array(model.mass_matrix(q)) @ dq
    e0 = 0.5 * dq0 @ np.array(model.mass_matrix((0, 0, 0, 1.0, 0, 0.5, 0))) @ dq0
    assert energies[0.0] == pytest.approx(e0, rel=1e-3)  # no hidden damping
    assert energies[0.05] < 0.5 * e0


def test_a_push_accelerates_the_arm_by_inverse_mass_times_jacobian_transpose(model):
    q = np.array(description.HOME) + np.array([0.2, 0.3, -0.1, -0.4, 0.3, 0.6, 0.1])
    wrench = np.array([5.0, -3.0, 8.0, 0.4, 0.2, -0.3])
    with ArmPlant(q0=q) as wam:
        wam.push("wam_tool", wrench[:3], wrench[3:], start=0.0, duration=0.002)
        assert len(wam.active_pushes()) == 1
        wam.step(_gravity(model, q))
        _, dq = wam.state()
        wam.step(_gravity(model, wam.state()[0]))
        wam.step(_gravity(model, wam.state()[0]))
        assert wam.active_pushes() == []
    jac = np.array(model.jacobian(q))
    ddq = np.linalg.solve(np.array(model.mass_matrix(q)), jac.T @ wrench)
    assert np.allclose(dq, ddq * 1e-3, rtol=1e-3, atol=1e-7)


def test_push_window_and_bad_pushes(wam):
    wam.push("wam_link3", (0, 0, 10.0), start=0.01, duration=0.005)
    active = []
    for _ in range(20):
        active.append(bool(wam.active_pushes()))
        wam.step(np.zeros(7))
    assert active == [False] * 10 + [True] * 5 + [False] * 5
    with pytest.raises(ValueError, match="unknown link 'hand'"):
        wam.push("hand", (1, 0, 0), start=0, duration=1)
    with pytest.raises(ValueError, match="duration must be > 0"):
        wam.push("wam_tool", (1, 0, 0), start=0, duration=0)


def test_obstacles_are_visual_by_default_and_report_distances(wam):
    tcp, _ = wam.tcp_pose()
    wam.add_obstacle("ball", tcp + [0.3, 0, 0], 0.05)
    wam.add_obstacle("wall", tcp + [0, 0.4, 0], 0.1, collides=True)
    assert wam.obstacle_distances() == pytest.approx({"ball": 0.3, "wall": 0.4})
    wam.move_obstacle("ball", tcp + [0, 0, -0.2])
    assert wam.obstacle_distances()["ball"] == pytest.approx(0.2)
    ball = wam.obstacles["ball"].body
    assert pybullet.getCollisionShapeData(ball, -1, physicsClientId=wam._p.id) == ()
    assert pybullet.getCollisionShapeData(wam.obstacles["wall"].body, -1,
                                          physicsClientId=wam._p.id) != ()
    wam.remove_obstacle("ball")
    assert list(wam.obstacle_distances()) == ["wall"]
    with pytest.raises(ValueError, match="radius must be > 0"):
        wam.add_obstacle("bad", tcp, -0.05)
    with pytest.raises(ValueError, match="exists already"):
        wam.add_obstacle("wall", tcp, 0.05)
    with pytest.raises(ValueError, match="unknown obstacle 'ball'"):
        wam.move_obstacle("ball", tcp)


def test_visual_obstacle_does_not_touch_the_arm(model):
    # A visual safety sphere right on the TCP must not change the motion at all.
    runs = []
    for with_sphere in (False, True):
        with ArmPlant() as wam:
            if with_sphere:
                wam.add_obstacle("on_tcp", wam.tcp_pose()[0], 0.1)
            for _ in range(300):
                wam.step(_gravity(model, wam.state()[0]) + 0.5)
            runs.append(wam.state())
    assert all(np.array_equal(a, b) for a, b in zip(*runs))


def test_head_and_glass(wam):
    mouth = np.array([0.6, 0.2, 0.3])
    centre = wam.add_head(mouth)
    assert np.linalg.norm(centre[:2]) > np.linalg.norm(mouth[:2])  # behind the mouth
    wam.attach_glass(radius=0.035, height=0.11, offset=0.05, axis=(0.6, 0.0, 0.8))
    body, _, _ = wam._glass
    for _ in range(50):
        wam.step(np.zeros(7))
    view = pybullet.computeViewMatrix([1.5, 0, 1], [0, 0, 0.5], [0, 0, 1])
    wam.camera_image(8, 8, view, pybullet.computeProjectionMatrixFOV(60, 1, 0.1, 5))  # places it
    tcp, quat = wam.tcp_pose()
    glass, turn = pybullet.getBasePositionAndOrientation(body, physicsClientId=wam._p.id)
    tool = np.array(pybullet.getMatrixFromQuaternion([*quat[1:], quat[0]])).reshape(3, 3)
    assert np.allclose(glass, tcp + 0.05 * tool[:, 2], atol=1e-9)  # 5 cm along the tool's z
    own = np.array(pybullet.getMatrixFromQuaternion(turn)).reshape(3, 3)[:, 2]
    assert np.allclose(own, tool @ [0.6, 0.0, 0.8], atol=1e-6)  # its axis the one asked for


def test_tcp_pose_is_the_models(wam, model):
    q = np.array([0.3, -0.5, 0.2, 1.2, -0.4, 0.7, 0.9])
    wam.set_state(q)
    pos, quat = wam.tcp_pose()
    ref_pos, ref_quat = (np.array(v).ravel() for v in model.tcp_pose(q))
    assert np.allclose(pos, ref_pos, atol=1e-6)
    assert min(np.abs(quat - ref_quat).max(), np.abs(quat + ref_quat).max()) < 1e-6


def _scripted_run():
    with ArmPlant(q0=(0.1, -1.5, 0.2, 2.5, 0.1, 0.3, 0.0), joint_damping=0.1) as wam:
        wam.push("wam_tool", (3.0, 0, -2.0), (0, 0.1, 0), start=0.05, duration=0.1)
        wam.add_obstacle("ball", (0.5, 0, 0.5), 0.05)
        trace = []
        for k in range(400):
            q, dq = wam.state()
            wam.step(np.sin(0.01 * k + np.arange(7)) * 3.0)
            trace.append(np.concatenate([q, dq]))
        return np.array(trace)


def test_identical_runs_give_bit_identical_states():
    first, second = _scripted_run(), _scripted_run()
    assert first.tobytes() == second.tobytes()


def test_bad_commands_are_rejected(wam):
    with pytest.raises(ValueError, match="7 finite torques"):
        wam.step(np.zeros(6))
    with pytest.raises(ValueError, match="7 finite torques"):
        wam.step([np.nan] * 7)
    with pytest.raises(ValueError, match="shape"):
        wam.set_state(np.zeros(3))
    with pytest.raises(ValueError, match="time_step must be > 0"):
        ArmPlant(time_step=0.0)


def test_importing_the_plant_prints_nothing():
    # pybullet's C code announces its build time on import; vic's commands keep quiet
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", "import vic.plant.arm"], capture_output=True,
                          text=True, check=True)
    assert done.stdout == "" and done.stderr == ""
