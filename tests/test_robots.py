"""A scenario names its robot (issue 21): `[robot] name = "panda"`, or a user's URDF with its
base and tool links and ready pose; mode 0 needs no demonstrations. The Panda and a user's
7-joint arm run end to end (their own controller FMU through FMPy, their own PyBullet plant,
the log, render) and hold still under gravity compensation; what cannot run is refused."""

import json

import numpy as np
import pytest
from click.testing import CliRunner
from test_user_urdf import arm_urdf

from vic.cli.main import main
from vic.logs.reader import read


def _run(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    out = tmp_path / "runs" / "r.mcap"
    result = CliRunner().invoke(main, ["run", str(path), "-o", str(out)])
    return result, out


def _holds_still(log, q0, tol=1e-4):
    assert len(log.t) == 2000
    assert np.abs(log.q - q0).max() < tol and np.abs(log.dq).max() < tol


def test_the_panda_holds_still_in_mode_0_from_a_three_line_scenario(tmp_path):
    from vic.model.robots import PANDA

    result, out = _run(tmp_path, 'duration = 2.0\n[robot]\nname = "panda"\n[controller]\n'
                                 'mode = 0\n')
    assert result.exit_code == 0, result.output
    log = read(out)
    _holds_still(log, np.array(PANDA.ready))
    assert log.urdf == PANDA.urdf.read_text()
    from vic.controller.gains import scale

    assert json.loads(log.metadata["robot"]) == {
        "name": "panda", "base_link": "panda_link0", "tool_link": "panda_tcp",
        "ellipsoid_scale": 1e-4 / scale(PANDA)["pos"]}  # the WAM's picture at its gains
    from fmpy import read_model_description

    assert "Franka Emika Panda" in read_model_description(out.with_suffix(".fmi3.fmu")).description
    frames = CliRunner().invoke(main, ["render", str(out), "-o", str(tmp_path / "p.gif"),
                                       "--size", "160x90", "--fps", "2"])
    assert frames.exit_code == 0, frames.output


def test_a_users_urdf_runs_from_the_scenario(tmp_path):
    (tmp_path / "arm.urdf").write_text(arm_urdf(7, seed=7))
    ready = [0.1, -0.4, 0.3, 0.8, -0.2, 0.5, 0.1]
    result, out = _run(tmp_path, f'duration = 2.0\n[robot]\nurdf = "arm.urdf"\n'
                                 f'base_link = "base"\ntool_link = "tool"\nready = {ready}\n'
                                 '[controller]\nmode = 0\n')
    assert result.exit_code == 0, result.output
    log = read(out)
    _holds_still(log, np.array(ready))
    assert log.urdf == (tmp_path / "arm.urdf").read_text()


@pytest.mark.parametrize("robot, controller, message", [
    ('name = "ur5"', "mode = 0", "robot.name, line 3: unknown robot 'ur5' (shipped: wam, panda)"),
    ('name = "panda"\nurdf = "arm.urdf"', "mode = 0", "give either name"),
    ('urdf = "arm.urdf"\nbase_link = "base"\nready = [0, 0, 0, 0, 0, 0, 0]', "mode = 0",
     "robot.tool_link, line 2: missing"),
    ('urdf = "arm.urdf"\nbase_link = "base"\ntool_link = "tool"\nready = [0, 0, 0, 0, 0, 0]',
     "mode = 0", "robot.ready, line 6: expected a list of 7 numbers"),
    ('urdf = "arm.urdf"\nbase_link = "base"\ntool_link = "hand"\nready = [0, 0, 0, 0, 0, 0, 0]',
     "mode = 0", "no link named 'hand' (the tool link)"),
    ('name = "panda"', "mode = 1", "mode = 0 (gravity compensation) needs neither"),
    ('name = "panda"\nstart = [0, 0, 0, 0, 0, 0, 0]', "mode = 0",
     "joint 4 = 0 rad is outside its limits [-3.0718, -0.0698]"),
    ('urdf = "arm.urdf"\nbase_link = "base"\ntool_link = "tool"\nready = [0, 0, 3, 0, 0, 0, 0]',
     "mode = 0", "robot.ready, line 6: joint 3 = 3 rad is outside its limits [-2.5, 2.5]"),
])
def test_a_robot_that_cannot_run_is_refused(tmp_path, robot, controller, message):
    (tmp_path / "arm.urdf").write_text(arm_urdf(7, seed=1))
    result, out = _run(tmp_path, f"duration = 1.0\n[robot]\n{robot}\n[controller]\n"
                                 f"{controller}\n")
    assert result.exit_code == 2, result.output
    assert message in result.output, result.output
    assert not out.parent.exists()


def test_vic_run_robots_lists_the_shipped_robots():
    result = CliRunner().invoke(main, ["robots"])
    assert result.exit_code == 0
    lines = result.output.splitlines()
    assert lines[0].startswith("wam     7 joints, reach 0.96 m") and "Barrett" in lines[0]
    assert lines[1].startswith("panda   7 joints, reach 1.09 m") and "Gaz" in lines[1]


def test_a_sweep_runs_the_robot_of_its_base(tmp_path):
    (tmp_path / "panda0.toml").write_text('duration = 0.5\n[robot]\nname = "panda"\n'
                                          '[controller]\nmode = 0\n')
    (tmp_path / "s.toml").write_text('base = "panda0.toml"\nmetrics = ["tracking_max_pos"]\n'
                                     '[[axes]]\nkey = "robot.joint_damping"\n'
                                     'values = [0.0, 0.5]\n')
    result = CliRunner().invoke(main, ["sweep", str(tmp_path / "s.toml"), "--in-process",
                                       "-o", str(tmp_path / "out"), "--keep-logs"])
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (tmp_path / "out" / "runs.jsonl").read_text()
            .splitlines()]
    assert len(rows) == 2 and not any(r["error"] for r in rows)
    for row in rows:
        log = read(tmp_path / "out" / row["log"])
        assert json.loads(log.metadata["robot"])["name"] == "panda"
        assert row["metrics"]["tracking_max_pos"] < 1e-6  # it held still


CUBE = """v -0.02 -0.02 -0.02
v 0.02 -0.02 -0.02
v 0.02 0.02 -0.02
v -0.02 0.02 -0.02
v -0.02 -0.02 0.02
v 0.02 -0.02 0.02
v 0.02 0.02 0.02
v -0.02 0.02 0.02
f 1 2 3 4
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
"""


def _with_meshes(text: str, uri: str) -> str:
    shape = f'<geometry><mesh filename="{uri}"/></geometry>'
    return text.replace("</inertial></link>", f"</inertial><visual>{shape}</visual>"
                                              f"<collision>{shape}</collision></link>")


@pytest.mark.parametrize("uri, packages", [
    ("package://my_arm/meshes/cube.obj", '["pkgs"]'),  # a package folder the scenario names
    ("package://description/meshes/cube.obj", "[]"),  # the URDF's own package, above it
    ("meshes/cube.obj", "[]"),  # relative to the URDF
])
def test_a_urdf_with_meshes_loads_as_users_have_it(tmp_path, uri, packages):
    for folder in (tmp_path / "pkgs" / "my_arm" / "meshes",
                   tmp_path / "description" / "meshes", tmp_path / "description" / "urdf" /
                   "meshes"):
        folder.mkdir(parents=True)
        (folder / "cube.obj").write_text(CUBE)
    urdf = tmp_path / "description" / "urdf" / "arm.urdf"
    urdf.write_text(_with_meshes(arm_urdf(7, seed=7), uri))
    ready = [0.1, -0.4, 0.3, 0.8, -0.2, 0.5, 0.1]
    robot = (f'[robot]\nurdf = "description/urdf/arm.urdf"\nbase_link = "base"\n'
             f'tool_link = "tool"\nready = {ready}\n')
    if packages != "[]":
        robot += f"packages = {packages}\n"
    result, out = _run(tmp_path, f"duration = 2.0\n{robot}[controller]\nmode = 0\n")
    assert result.exit_code == 0, result.output
    log = read(out)
    _holds_still(log, np.array(ready))
    assert "package://" not in log.urdf and str(tmp_path) in log.urdf  # resolved for render
    frames = CliRunner().invoke(main, ["render", str(out), "-o", str(tmp_path / "v.gif"),
                                       "--size", "160x90", "--fps", "2"])
    assert frames.exit_code == 0, frames.output


def test_a_mesh_that_cannot_be_found_is_refused_naming_it(tmp_path):
    (tmp_path / "arm.urdf").write_text(_with_meshes(arm_urdf(7, seed=7),
                                                    "package://nowhere/meshes/cube.obj"))
    result, out = _run(tmp_path, 'duration = 1.0\n[robot]\nurdf = "arm.urdf"\n'
                                 'base_link = "base"\ntool_link = "tool"\n'
                                 'ready = [0, 0, 0, 0, 0, 0, 0]\n[controller]\nmode = 0\n')
    assert result.exit_code == 2, result.output
    assert "mesh 'package://nowhere/meshes/cube.obj': package 'nowhere' not found" in \
        result.output
    assert not out.parent.exists()


def test_a_six_joint_arm_with_package_meshes_runs_every_mode(tmp_path):
    """Six joints: J is square, so the joint null-space term is empty (tau_null = 0); modes
    1 and 2 hold the TCP against a push and bring it back, through FMI 3 and FMI 2."""
    from vic.learning.schedule import hold, save
    from vic.model.robots import Robot
    from vic.model.arm import model_of

    folder = tmp_path / "pkgs" / "six_arm" / "meshes"
    folder.mkdir(parents=True)
    (folder / "cube.obj").write_text(CUBE)
    urdf = tmp_path / "six.urdf"
    urdf.write_text(_with_meshes(arm_urdf(6, seed=3), "package://six_arm/meshes/cube.obj"))
    ready = [0.1, -0.4, 0.3, 0.8, -0.2, 0.5]
    robot = Robot("six", "six", urdf, "base", "tool", tuple(ready), tuple(ready), 0.0, "test",
                  packages=(tmp_path / "pkgs",))
    pos, quat = (np.array(v).ravel() for v in model_of(robot).tcp_pose(ready))
    save(hold(pos, quat, 3.0), tmp_path / "hold.vics")
    arm = (f'[robot]\nurdf = "six.urdf"\nbase_link = "base"\ntool_link = "tool"\n'
           f'ready = {ready}\npackages = ["pkgs"]\n')
    result, out = _run(tmp_path, f"duration = 2.0\n{arm}[controller]\nmode = 0\n")
    assert result.exit_code == 0, result.output
    log = read(out)
    _holds_still(log, np.array(ready))
    assert log.q.shape == (2000, 6) and json.loads(log.metadata["robot"])["tool_link"] == "tool"
    push = '[[pushes]]\nlink = "tool"\nforce = [10.0, 0.0, 0.0]\nstart = 0.5\nduration = 0.3\n'
    for mode, fmi in ((1, "3"), (2, "2")):
        path = tmp_path / f"m{mode}.toml"
        path.write_text(f'duration = 3.0\n{arm}[controller]\nmode = {mode}\n'
                        f'schedule = "hold.vics"\n{push}')
        out = tmp_path / f"m{mode}.mcap"
        result = CliRunner().invoke(main, ["run", str(path), "-o", str(out), "--fmi", fmi])
        assert result.exit_code == 0, result.output
        log = read(out)
        error = np.linalg.norm(log.ee_pos - log.ref_pos, axis=1)
        assert error[:500].max() < 1e-5  # held before the push
        assert 0.02 < error.max() < 0.07  # 10 N on 150 N/m for 0.3 s: pushed, not thrown
        assert error[-1] < 1e-3 and np.abs(log.dq[-1]).max() < 0.05  # and back
        assert not np.any(log.controller["tau_null"])  # no joint null space
    info = CliRunner().invoke(main, ["info", str(out)])
    assert "robot      six, 6 joints (base to tool)" in info.output, info.output


def test_a_tool_offset_moves_the_tcp_by_a_fixed_transform(tmp_path):
    """[robot] tool_offset / tool_rpy: the TCP is the tool link's frame moved by them; what the
    FMU reports as the TCP is PyBullet's panda_tcp frame composed with the offset."""
    import pybullet

    from vic.model.robots import PANDA

    result, out = _run(tmp_path, 'duration = 1.0\n[robot]\nname = "panda"\n'
                                 'tool_offset = [0.01, -0.02, 0.05]\ntool_rpy = [0.0, 0.0, 0.3]\n'
                                 '[controller]\nmode = 0\n')
    assert result.exit_code == 0, result.output
    log = read(out)
    assert np.abs(log.q - np.array(PANDA.ready)).max() < 1e-4  # held still
    assert json.loads(log.metadata["robot"])["tool_link"] == "vic_tcp"
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(PANDA.urdf), useFixedBase=True, physicsClientId=client)
        names = {pybullet.getJointInfo(body, j, physicsClientId=client)[12].decode(): j
                 for j in range(pybullet.getNumJoints(body, physicsClientId=client))}
        for j, qj in enumerate(log.q[-1]):
            pybullet.resetJointState(body, j, float(qj), physicsClientId=client)
        state = pybullet.getLinkState(body, names["panda_tcp"], computeForwardKinematics=True,
                                      physicsClientId=client)
        pos, orn = pybullet.multiplyTransforms(
            state[4], state[5], [0.01, -0.02, 0.05],
            pybullet.getQuaternionFromEuler([0, 0, 0.3]), physicsClientId=client)
    finally:
        pybullet.disconnect(client)
    assert np.allclose(log.ee_pos[-1], pos, atol=1e-6)
    x, y, z, w = orn
    assert abs(np.dot(log.ee_quat[-1], [w, x, y, z])) == pytest.approx(1, abs=1e-7)
    bad, _ = _run(tmp_path, 'duration = 1.0\n[robot]\nname = "panda"\ntool_offset = [0.1, 0]\n'
                            '[controller]\nmode = 0\n', name="bad.toml")
    assert bad.exit_code == 2 and "robot.tool_offset" in bad.output and "3 numbers" in bad.output
