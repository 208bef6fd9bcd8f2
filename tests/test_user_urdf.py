"""URDFs vic did not write, made here as users have them (issue 21): a `world` link fixed to
the base, fixed joints inside the chain, a gripper with prismatic fingers after the tool, a
continuous joint on another branch. A 7-joint and a 6-joint arm: the chain is read from base
to tool, and vic's CasADi model of it (TCP pose, Jacobian, g(q), M(q)) equals PyBullet's. And
the refusals, each naming the file and the link or joint."""

import numpy as np
import pybullet
import pytest

from vic.model.robots import Robot
from vic.model.urdf import UrdfError
from vic.model.arm import build_model


def _inertial(rng, mass=None) -> str:
    """A physically feasible inertial (principal moments a + b, a + c, b + c, turned)."""
    m = mass if mass is not None else rng.uniform(0.5, 4.0)
    scale = 1 if mass is None or mass > 0.01 else 1e-6
    a, b, c = rng.uniform(0.01, 0.05, 3) * scale
    com = rng.uniform(-0.05, 0.05, 3)
    return (f'<inertial><origin xyz="{com[0]} {com[1]} {com[2]}" rpy="0.1 -0.2 0.3"/>'
            f'<mass value="{m}"/><inertia ixx="{b + c}" ixy="{0.001 * scale}" ixz="0" '
            f'iyy="{a + c}" iyz="{0.002 * scale}" izz="{a + b}"/></inertial>')


def arm_urdf(n: int, seed: int, **changes) -> str:
    """An n-joint arm: world -> base (fixed) -> link1 ... linkn, a fixed 'wrist_mount' between
    joints 3 and 4, a flange, a tool and two prismatic fingers after it, a continuous
    'camera' joint on the base."""
    rng = np.random.default_rng(seed)
    parts = ['<?xml version="1.0"?><robot name="user_arm">', '<link name="world"/>',
             f'<link name="base">{_inertial(rng, 5.0)}</link>',
             '<joint name="world_joint" type="fixed"><parent link="world"/>'
             '<child link="base"/><origin xyz="0 0 {z}" rpy="0 0 0"/></joint>'
             .format(z=0.5 if changes.get("world_offset") else 0),
             f'<link name="camera">{_inertial(rng, 0.2)}</link>',
             '<joint name="camera_pan" type="continuous"><parent link="base"/>'
             '<child link="camera"/><axis xyz="0 0 1"/></joint>']
    parent = "base"
    for i in range(1, n + 1):
        if i == 4:  # a fixed joint inside the chain
            parts += [f'<link name="wrist_mount">{_inertial(rng, 0.3)}</link>',
                      f'<joint name="mount" type="fixed"><parent link="{parent}"/>'
                      '<child link="wrist_mount"/><origin xyz="0 0.02 0.05" rpy="0 0 0.4"/>'
                      '</joint>']
            parent = "wrist_mount"
        xyz = rng.uniform(-0.1, 0.3, 3) if i > 1 else np.array([0, 0, 0.2])
        rpy = rng.uniform(-1.6, 1.6, 3)
        axis = ["0 0 1", "0 1 0", "1 0 0"][i % 3]
        inertial = _inertial(rng)
        if i == 5 and changes.get("bad_inertia"):  # PyBullet would set it to zero, silently
            inertial = inertial.replace('ixy="0.001"', 'ixy="0.5"')
        parts += [f'<link name="link{i}">{inertial}</link>',
                  f'<joint name="joint{i}" type="{changes.get(f"joint{i}", "revolute")}">'
                  f'<parent link="{parent}"/><child link="link{i}"/>'
                  f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'
                  f'<axis xyz="{axis}"/><limit lower="-2.5" upper="2.5" effort="50" '
                  'velocity="2"/></joint>']
        parent = f"link{i}"
    tool_inertial = "" if changes.get("massless_tool") else _inertial(rng, 0.000001)
    parts += [f'<link name="tool">{tool_inertial}</link>',
              f'<joint name="tool_joint" type="fixed"><parent link="{parent}"/>'
              '<child link="tool"/><origin xyz="0 0 0.1" rpy="0 0 0"/></joint>']
    for side, y in (("left", 0.02), ("right", -0.02)):
        parts += [f'<link name="finger_{side}">{_inertial(rng, 0.000001)}</link>',
                  f'<joint name="finger_{side}_joint" type="prismatic"><parent link="tool"/>'
                  f'<child link="finger_{side}"/><origin xyz="0 {y} 0.02" rpy="0 0 0"/>'
                  '<axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/>'
                  '</joint>']
    return "".join(parts) + "</robot>"


def _robot(path, base="base", tool="tool") -> Robot:
    return Robot(name="user", title="user's arm", urdf=path, base_link=base, tool_link=tool, ready=(0.0,) * 7,
                 home=(0.0,) * 7, joint_damping=0.0, source="a test")


@pytest.mark.parametrize("n", [7, 6])
def test_a_users_arm_is_read_from_base_to_tool_and_modelled_as_pybullet_does(tmp_path, n):
    path = tmp_path / "arm.urdf"
    path.write_text(arm_urdf(n, seed=n))
    robot = _robot(path)
    chain = robot.chain
    assert chain.root == "base"
    assert robot.joint_names == tuple(f"joint{i}" for i in range(1, n + 1))
    assert [j.name for j in chain.joints if j.type == "fixed"] == ["mount", "tool_joint"]
    model = build_model(path, "tool", base="base")

    client = pybullet.connect(pybullet.DIRECT)
    try:
        pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
        body = pybullet.loadURDF(str(path), useFixedBase=True,
                                 flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                                 physicsClientId=client)
        info = [pybullet.getJointInfo(body, j, physicsClientId=client)
                for j in range(pybullet.getNumJoints(body, physicsClientId=client))]
        index = {i[12].decode(): i[0] for i in info}
        movable = [i[0] for i in info if i[2] != pybullet.JOINT_FIXED]  # arm, camera, fingers
        arm = [index[f"link{k}"] for k in range(1, n + 1)]
        rng = np.random.default_rng(0)
        for q in rng.uniform(-2.5, 2.5, size=(10, n)):
            full = {j: 0.0 for j in movable}
            full.update(dict(zip(arm, q)))
            for j, v in full.items():
                pybullet.resetJointState(body, j, v, 0.0, physicsClientId=client)
            state = pybullet.getLinkState(body, index["tool"], computeForwardKinematics=True,
                                          physicsClientId=client)
            pos, _ = (np.array(v).ravel() for v in model.tcp_pose(q))
            assert np.allclose(pos, state[4], atol=1e-6)
            values = [full[j] for j in movable]
            zero = [0.0] * len(movable)
            lin, ang = pybullet.calculateJacobian(body, index["tool"], [0, 0, 0], values, zero,
                                                  zero, physicsClientId=client)
            columns = [movable.index(j) for j in arm]
            assert np.allclose(np.array(model.jacobian(q)),
                               np.vstack([lin, ang])[:, columns], atol=1e-9)
            # PyBullet's g(q) and M(q) include the camera (on the base: no arm torque) and
            # the fingers after the tool, which vic's model ignores (1 mg each here).
            tau = np.array(pybullet.calculateInverseDynamics(body, values, zero, zero,
                                                             physicsClientId=client))
            mass = np.array(pybullet.calculateMassMatrix(body, values, physicsClientId=client))
            assert np.allclose(np.array(model.gravity(q)).ravel(), tau[columns], atol=1e-4)
            assert np.allclose(np.array(model.mass_matrix(q)), mass[np.ix_(columns, columns)],
                               rtol=0, atol=1e-5)
    finally:
        pybullet.disconnect(client)


@pytest.mark.parametrize("changes, base, tool, message", [
    ({"joint3": "prismatic"}, "base", "tool", "joint 'joint3': joint type 'prismatic'"),
    ({"joint2": "continuous"}, "base", "tool", "joint 'joint2': a continuous joint has no limits"),
    ({}, "base", "gripper", "no link named 'gripper' (the tool link)"),
    ({}, "pedestal", "tool", "no link named 'pedestal' (the base link)"),
    ({}, "camera", "tool", "link 'camera' (the base) is not on the way"),
    ({"massless_tool": True}, "base", "tool", "link 'tool': no <inertial>"),
    ({"bad_inertia": True}, "base", "tool", "link 'link5': the inertia is not physically"),
    ({"world_offset": True}, "base", "tool",
     "joint 'world_joint' above the base link 'base' must be fixed at the origin"),
    ({}, "link2", "tool", "joint 'joint2' above the base link 'link2' must be fixed"),
])
def test_a_users_urdf_that_cannot_be_controlled_is_refused(tmp_path, changes, base, tool,
                                                          message):
    path = tmp_path / "arm.urdf"
    path.write_text(arm_urdf(7, seed=1, **changes))
    with pytest.raises(UrdfError) as err:
        _robot(path, base, tool).chain
    assert str(path) in str(err.value) and message in str(err.value), str(err.value)


def test_an_arm_of_fewer_than_six_joints_is_refused(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(arm_urdf(5, seed=1))
    with pytest.raises(UrdfError, match="5 revolute joints from 'base' to 'tool'; vic needs at "
                                        "least 6"):
        _robot(path).chain
