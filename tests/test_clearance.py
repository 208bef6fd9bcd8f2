"""The whole arm's clearance (vic.model.geometry, vic.cosim.clearance) against PyBullet's own
closest points between the URDF's collision shapes and the obstacle, replayed from logged
joint states: the WAM, the Panda, a user's URDF with mesh links, and a held glass. And where
it is reported: the summary, the log's /arm_clearance, sweeps' arm_clearance metrics."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from test_robots import CUBE, _with_meshes
from test_user_urdf import arm_urdf

from vic.cli.main import main
from vic.cosim.clearance import ArmClearance
from vic.cosim.script import Script
from vic.logs.reader import read
from vic.model import geometry
from vic.plant.arm import ArmPlant
from vic.scenario import load
from vic.workflows.run import run

BASELINES = Path(__file__).resolve().parent / "baselines"


def _pybullet(scenario, q, centres) -> np.ndarray:
    """(n, k) PyBullet's smallest distance between any link (and the glass) and each sphere."""
    plant = ArmPlant(robot=scenario.robot, q0=q[0])
    try:
        spheres = [plant.add_obstacle(ob.name, c, ob.radius, collides=True).body
                   for ob, c in zip(scenario.obstacles, centres[0])]
        glass = None
        if scenario.glass is not None:
            radius, height, offset, axis = scenario.glass
            p = plant._p
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height)
            glass = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape)
            turn = plant._turn_onto(axis)  # PyBullet's own axis-angle quaternion
        out = np.empty(centres.shape[:2])
        for i, (qi, ci) in enumerate(zip(q, centres)):
            plant.set_state(qi)
            if glass is not None:
                state = plant._p.getLinkState(plant.robot, plant._tool, computeForwardKinematics=True)
                pos, orn = plant._p.multiplyTransforms(state[4], state[5], [0, 0, offset], turn)
                plant._p.resetBasePositionAndOrientation(glass, pos, orn)
            for k, (body, c) in enumerate(zip(spheres, ci)):
                plant._p.resetBasePositionAndOrientation(body, c.tolist(), [0, 0, 0, 1])
                points = plant._p.getClosestPoints(plant.robot, body, 5.0)
                if glass is not None:
                    points += plant._p.getClosestPoints(glass, body, 5.0)
                out[i, k] = min(p[8] for p in points)
        return out
    finally:
        plant.close()


def _replay(scenario, log, every=25):
    steps = np.arange(0, len(log.t), every)
    centres = Script(scenario).steps(0, len(log.t))[0][steps, :len(scenario.obstacles)]
    return log.q[steps], centres


@pytest.mark.parametrize("name, law", [("one_obstacle", "vic"), ("two_obstacles", "vic"),
                                       ("one_obstacle", "paper"), ("one_obstacle_panda", "paper")])
def test_the_arms_clearance_is_pybullets_on_the_shipped_robots(name, law):
    scenario = load(name)
    if law == "paper" and scenario.parameters.get("avoid_arm", True):
        scenario = dataclasses.replace(scenario.papers_law(), glass=None)  # as recorded
        log = read(BASELINES / "paper" / f"{name}.mcap")
    else:
        log = read(BASELINES / f"{name}.mcap")
    q, centres = _replay(scenario, log)
    vic, _ = ArmClearance(scenario).measure(q, centres)
    assert np.abs(vic - _pybullet(scenario, q, centres)).max() < 1e-3
    # the paper's law runs the arm into the ball (issue 22); vic's keeps it and the glass out
    assert vic.min() < 0 if law == "paper" else vic.min() > 0.005


READY = [0.1, -0.4, 0.3, 0.8, -0.2, 0.5, 0.1]


def _mesh_arm(tmp_path):
    """A user's URDF whose links are OBJ meshes, holding a tilted glass, and one ball."""
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "cube.obj").write_text(CUBE)
    (tmp_path / "arm.urdf").write_text(_with_meshes(arm_urdf(7, seed=7), "meshes/cube.obj"))
    path = tmp_path / "s.toml"
    path.write_text(f'duration = 1.0\n[robot]\nurdf = "arm.urdf"\nbase_link = "base"\n'
                    f'tool_link = "tool"\nready = {READY}\n[controller]\nmode = 0\n'
                    '[scene]\nglass = true\nglass_radius = 0.03\nglass_height = 0.1\n'
                    'glass_axis = [0.6, 0.0, 0.8]\n'
                    '[[obstacles]]\nname = "ball"\nradius = 0.05\nposition = [0.0, 0.0, 0.0]\n')
    return load(path)


def test_a_users_mesh_links_and_a_held_glass_are_measured_as_pybullet_does(tmp_path):
    scenario = _mesh_arm(tmp_path)
    ready = READY
    arm = ArmClearance(scenario)
    assert arm.names[-1] == geometry.GLASS and {s.kind for s in arm.shapes} == {"hull", "cylinder"}
    plant = ArmPlant(robot=scenario.robot, q0=ready)
    tcp = np.array(plant._p.getLinkState(plant.robot, plant._tool)[4])
    plant.close()
    rng = np.random.default_rng(0)
    q = np.array(ready) + rng.normal(0, 0.3, (40, 7))
    centres = (tcp + rng.uniform(-0.25, 0.25, (40, 3)))[:, None, :]  # around the hand
    vic, part = arm.measure(q, centres)
    assert np.abs(vic - _pybullet(scenario, q, centres)).max() < 1e-3
    assert geometry.GLASS in {arm.names[p] for p in part.ravel()}


@pytest.mark.parametrize("name", ["one_obstacle", "two_obstacles", "one_obstacle_panda",
                                  "mesh arm"])
def test_the_c_measure_is_the_numpy_geometrys(name, tmp_path):
    """clearance.c against vic.model.geometry's numpy, written independently: every shape
    kind (the WAM's spheres and cylinders and glass, the Panda's boxes, a user's hulls),
    spheres around the hand, inside shapes and out (the shapes C skips by their bounding
    balls and planes change nothing)."""
    scenario = _mesh_arm(tmp_path) if name == "mesh arm" else load(name)
    arm = ArmClearance(scenario)
    rng = np.random.default_rng(3)
    q = np.asarray(scenario.robot.ready) + rng.normal(0, 0.8, (400, arm.n_joints))
    hand = geometry.link_poses(arm.links, q)[scenario.robot.tool_link][1]
    k = len(scenario.obstacles)
    centres = hand[:, None, :] + rng.uniform(-0.3, 0.3, (400, k, 3))
    best, which = arm.measure(q, centres)
    reference, _ = geometry.distances(arm.shapes, geometry.link_poses(arm.links, q), centres,
                                      arm.radii)
    assert (best < 0).any() and (best > 0).any()
    np.testing.assert_allclose(best, reference, rtol=0, atol=1e-12)
    # the part named is one whose own distance is the smallest (equal ones: either)
    for s in set(which.ravel()):
        at = which == s
        own, _ = geometry.distances([arm.shapes[s]], geometry.link_poses(arm.links, q[at.any(1)]),
                                    centres[at.any(1)], arm.radii)
        np.testing.assert_allclose(own[at[at.any(1)]], best[at], rtol=0, atol=1e-12)
    # with a ceiling (the PyBullet loop's contact test): exact below it, the ceiling above
    capped, _ = arm.measure(q, centres, ceiling=0.02)
    np.testing.assert_array_equal(capped, np.minimum(best, 0.02))
    with pytest.raises(ValueError, match="expected"):
        arm.measure(q[:, :3], centres)


def test_the_summary_the_log_and_a_sweep_report_the_arms_clearance(tmp_path):
    out = tmp_path / "o.mcap"
    result = CliRunner().invoke(main, ["run", "two_obstacles", "-o", str(out)])
    assert result.exit_code == 0, result.output
    log = read(out)
    scenario = load("two_obstacles")
    summary = log.metadata["summary"]
    every, _ = ArmClearance(scenario).measure(log.q, Script(scenario).steps(0, len(log.t))[0][:, :2])
    active = Script(scenario).steps(0, len(log.t))[1][:, :2]
    for k, ob in enumerate(scenario.obstacles):  # every step, where the obstacle is there
        assert summary["min_arm_clearance"][ob.name] == pytest.approx(every[active[:, k], k].min())
        assert f"obstacle {ob.name:<7} minimum clearance TCP" in result.output
        assert summary["arm_clearance_part"][ob.name] in ("wam_link7", "wam_link6", "glass")
        assert summary["min_arm_clearance"][ob.name] > 0.005  # vic's law: kept clear
    assert "the arm went inside it" not in result.output and "touched" not in result.output
    logged = log.arm_clearance
    assert logged["obstacles"] == ["first", "second"] and len(logged["time"]) == len(log.t) // 10
    assert np.allclose(logged["distance"], every[::10])
    sweep = tmp_path / "s.toml"
    sweep.write_text('base = "one_obstacle"\nmetrics = ["arm_clearance.ball", "clearance.ball"]\n'
                     'set = { duration = 3.0 }\n[[axes]]\nkey = "obstacles[0].radius"\n'
                     'values = [0.04, 0.05]\n')
    result = CliRunner().invoke(main, ["sweep", str(sweep), "--in-process", "-o",
                                       str(tmp_path / "sweep")])
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in (tmp_path / "sweep" / "runs.jsonl").read_text()
            .splitlines()]
    arm = sorted(r["metrics"]["arm_clearance.ball"] for r in rows)
    assert 0.005 < arm[0] and all(r["metrics"]["clearance.ball"] > arm[0] for r in rows)


def test_a_solid_obstacle_stops_the_arm_and_the_summary_says_so(tmp_path):
    out = tmp_path / "solid.mcap"
    result = CliRunner().invoke(main, ["run", "one_obstacle_solid", "-o", str(out)])
    assert result.exit_code == 0, result.output
    log = read(out)
    summary = log.metadata["summary"]
    steps, peak = summary["contact_steps"]["ball"], summary["peak_contact_force"]["ball"]
    assert steps > 100 and 5 < peak < 200  # it leans on the ball, and is held
    assert f"touched by the arm in {steps} steps, peak force {peak:.1f} N" in result.output
    assert summary["min_arm_clearance"]["ball"] > -0.002  # contact keeps it out (to Bullet's slop)
    ghost = load("one_obstacle_solid").papers_law()  # the same ball, solid = false
    run(dataclasses.replace(ghost, output=tmp_path / "ghost.mcap"))
    ghost = read(tmp_path / "ghost.mcap").metadata["summary"]  # no contact: it goes in
    assert ghost["min_arm_clearance"]["ball"] < -0.02 and ghost["contact_steps"] == {}
    contacts = log.contacts  # every touching step, and the step each contact ends
    touching = contacts["force"][:, 0] > 0
    assert touching.sum() == steps and len(contacts["time"]) - steps <= 10


def test_a_solid_obstacle_is_there_only_while_it_is_active(tmp_path):
    from vic.model.robots import WAM
    from vic.model.arm import model_of

    tcp = np.array(model_of(WAM).tcp_pose(WAM.ready)[0]).ravel()
    path = tmp_path / "s.toml"
    path.write_text('duration = 1.0\n[controller]\nmode = 0\n[[obstacles]]\nname = "ball"\n'
                    f'radius = 0.05\nposition = {tcp.tolist()}\nappear = 0.5\n')
    out = tmp_path / "s.mcap"
    result = CliRunner().invoke(main, ["run", str(path), "-o", str(out)])
    assert result.exit_code == 0, result.output
    log = read(out)
    assert np.abs(log.q[:500] - np.array(WAM.ready)).max() < 1e-4  # nothing there yet
    assert log.contacts["time"].min() == pytest.approx(0.5, abs=2e-3)  # then it pushes
    assert np.abs(log.q[-1] - np.array(WAM.ready)).max() > 1e-3


def test_a_robot_without_collision_shapes_has_no_arm_clearance(tmp_path):
    (tmp_path / "arm.urdf").write_text(arm_urdf(7, seed=7))  # inertials only, no <collision>
    path = tmp_path / "s.toml"
    path.write_text('duration = 1.0\n[robot]\nurdf = "arm.urdf"\nbase_link = "base"\n'
                    'tool_link = "tool"\nready = [0.1, -0.4, 0.3, 0.8, -0.2, 0.5, 0.1]\n'
                    '[controller]\nmode = 0\n[[obstacles]]\nname = "ball"\nradius = 0.05\n'
                    'position = [0.0, 0.0, 0.0]\n')
    assert ArmClearance.of(load(path)) is None  # the summary then gives the TCP's alone
    assert ArmClearance.of(load("give_water")) is None  # and so does a run without obstacles
    assert ArmClearance.of(load("one_obstacle")) is not None


def test_contacts_are_read_every_step_unless_every_collision_shape_is_measured(tmp_path):
    """The PyBullet loop skips contact reads by the measured clearance only when the measure
    holds every collision shape of the URDF: a table on a link above the chain's base (which
    PyBullet collides, vic does not measure) makes it read every step."""
    from vic.cosim import runner

    scenario = _mesh_arm(tmp_path)
    assert ArmClearance(scenario).covers(scenario.robot.description)
    clearance, radii, near = runner._solids(scenario)
    assert clearance is not None and radii == [0.05] and near == runner.CONTACT_NEAR
    table = ('<link name="world"><collision><geometry><box size="1 1 0.02"/></geometry>'
             '</collision></link>')
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(urdf.read_text().replace('<link name="world"/>', table))
    scenario = load(tmp_path / "s.toml")
    assert not ArmClearance(scenario).covers(scenario.robot.description)
    assert runner._solids(scenario)[0] is None  # not measured: every step's contacts read
    assert runner._solids(load("give_water")) is None  # no solid obstacle: none read
