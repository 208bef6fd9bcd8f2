"""vic's gains carried over to another robot by its apparent inertia (vic.controller.gains):
the scale against one computed here from PyBullet's Jacobian and mass matrix of each URDF,
the WAM's gains untouched, and the scaled numbers where they are used (the fit's options, the
FMU's starts)."""

import numpy as np
import pybullet
import pytest

from vic.controller import contract, gains
from vic.learning.options import FitOptions
from vic.model.robots import PANDA, WAM


def _apparent(robot) -> tuple[float, float]:
    """The means of the diagonals of (J M^-1 J^T)^-1's blocks at ready, by PyBullet."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(robot.urdf), useFixedBase=True,
                                 flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                 physicsClientId=client)
        joints = {pybullet.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
                  for j in range(pybullet.getNumJoints(body, physicsClientId=client))}
        links = {pybullet.getJointInfo(body, j, physicsClientId=client)[12].decode(): j
                 for j in joints.values()}
        movable = [j for j in joints.values()
                   if pybullet.getJointInfo(body, j, physicsClientId=client)[2] != pybullet.JOINT_FIXED]
        q = dict(zip((joints[n] for n in robot.joint_names), robot.ready))
        for j in movable:
            pybullet.resetJointState(body, j, q.get(j, 0.0), physicsClientId=client)
        full = [q.get(j, 0.0) for j in movable]
        zero = [0.0] * len(full)
        lin, ang = pybullet.calculateJacobian(body, links[robot.tool_link], [0, 0, 0], full,
                                              zero, zero, physicsClientId=client)
        mass = np.array(pybullet.calculateMassMatrix(body, full, physicsClientId=client))
    finally:
        pybullet.disconnect(client)
    columns = [movable.index(joints[n]) for n in robot.joint_names]
    jac = np.vstack([lin, ang])[:, columns]
    mass = mass[np.ix_(columns, columns)]
    apparent = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
    return np.trace(apparent[:3, :3]) / 3, np.trace(apparent[3:, 3:]) / 3


def test_the_scale_is_the_apparent_inertia_over_the_wams_by_pybullet():
    (pos, ori), (wam_pos, wam_ori) = _apparent(PANDA), _apparent(WAM)
    assert gains.apparent_inertia(PANDA) == pytest.approx((pos, ori), rel=1e-9)
    assert gains.apparent_inertia(WAM) == pytest.approx((wam_pos, wam_ori), rel=1e-9)
    assert gains.scale(PANDA) == pytest.approx({"pos": pos / wam_pos, "ori": ori / wam_ori},
                                               rel=1e-9)
    # the hand 0.21 m beyond the wrist: about 3 times the mass, 40 times the inertia
    assert 2 < gains.scale(PANDA)["pos"] < 4 and 30 < gains.scale(PANDA)["ori"] < 60


def test_the_wams_gains_are_the_reference_and_unchanged():
    assert gains.scale(WAM) == {"pos": 1.0, "ori": 1.0}
    assert FitOptions.for_robot(WAM, period=0.2) == FitOptions(period=0.2)
    starts = {v.name: v.start for v in contract.variables(WAM)}
    assert {k: starts[k] for k in gains.GAINS} == {
        "k_pos_min": 150.0, "k_pos_max": 1000.0, "k_ori_min": 0.5, "k_ori_max": 6.0,
        "null_stiffness_pos": 100.0, "null_stiffness_arm": 600.0, "null_stiffness_ori": 0.5,
        "null_damping_pos": 35.0, "null_damping_ori": 0.03, "k_avoid": 5.0, "k_avoid_arm": 60.0}


def test_another_robots_gains_scale_stiffness_damping_and_force_together():
    s = gains.scale(PANDA)
    options = FitOptions.for_robot(PANDA, period=0.2)
    assert options.period == 0.2
    assert options.position_range == pytest.approx((150 * s["pos"], 1000 * s["pos"]))
    assert options.orientation_range == pytest.approx((0.5 * s["ori"], 6 * s["ori"]))
    assert (options.mass, options.inertia) == pytest.approx((3 * s["pos"], 0.0005 * s["ori"]))
    starts = {v.name: v.start for v in contract.variables(PANDA)}
    wam = {v.name: v.start for v in contract.variables(WAM)}
    for name, (_, block) in gains.GAINS.items():
        assert starts[name] == pytest.approx(s[block] * wam[name])
    # omega = sqrt(K / Lambda) and zeta = D / (2 sqrt(K Lambda)) are the WAM's
    lam, lam_wam = gains.apparent_inertia(PANDA)[0], gains.apparent_inertia(WAM)[0]
    zeta = starts["null_damping_pos"] / (2 * np.sqrt(starts["null_stiffness_pos"] * lam))
    zeta_wam = wam["null_damping_pos"] / (2 * np.sqrt(wam["null_stiffness_pos"] * lam_wam))
    assert zeta == pytest.approx(zeta_wam)
