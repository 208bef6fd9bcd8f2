"""The plant FMU (vic.plant.export), loaded through FMPy: valid, its dynamics PyBullet's inverse
dynamics (M(q) ddq + c + g = tau on states it reaches), its parameters, FMU states, strict
state checks; and `--plant fmu`: the same runs as the PyBullet plant on every shipped scenario
without contact, and its refusals."""

import shutil
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pybullet
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from vic import resources
from vic.logs.reader import read
from vic.model.arm import model_of
from vic.model.robots import PANDA, WAM
from vic.plant import contract
from vic.plant.arm import ArmPlant
from vic.plant.export import MODEL_IDENTIFIER, export_plant
from vic.scenario import load
from vic.workflows.run import run

pytestmark = pytest.mark.skipif(not shutil.which("cc"), reason="needs a C compiler")


@pytest.mark.parametrize("fmi, scalar, robot", [(3, False, WAM), (3, True, WAM), (2, False, WAM),
                                                (3, False, PANDA), (2, False, PANDA)])
def test_the_plant_fmu_is_valid(tmp_path, fmi, scalar, robot):
    fmu = export_plant(tmp_path / "plant.fmu", fmi, robot, scalar=scalar)
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    names = {v.name for v in md.modelVariables}
    n = len(robot.ready)
    if fmi == 3 and not scalar:
        assert {"q", "dq", "tau", "force", "moment", "tcp_position", "q0"} <= names
    else:
        assert {f"q[{n}]", f"tau[{n}]", "force[3]", "tcp_quaternion[4]"} <= names
        assert "q" not in names


class Plant:
    """The plant FMU through FMPy's FMI 3 API, elements addressed one by one (its scalar value
    references, which the array interface's binary answers as well)."""

    def __init__(self, folder, robot, **parameters):
        md = read_model_description(folder)
        self.n = len(robot.ready)
        self.off = contract.offsets(self.n)
        self.count = {v.name: v.count for v in contract.variables(robot)}
        self.fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=folder,
                             modelIdentifier=MODEL_IDENTIFIER, instanceName="plant")
        self.fmu.instantiate()
        self.fmu.enterInitializationMode(startTime=0.0)
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.exitInitializationMode()
        self.time = 0.0

    def refs(self, name):
        return [contract.SCALAR_BASE + self.off[name] + e for e in range(self.count[name])]

    def set(self, name, values):
        values = np.atleast_1d(np.asarray(values, float))
        refs = self.refs(name)
        self.fmu.setFloat64(refs, list(np.broadcast_to(values, len(refs))))

    def get(self, name):
        return np.array(self.fmu.getFloat64(self.refs(name)))

    def step(self, h=1e-3):
        self.fmu.doStep(self.time, h)
        self.time += h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="module", params=["wam", "panda"])
def built(request, tmp_path_factory):
    """(robot, the extracted FMI 3 plant FMU, a PyBullet client and body of the robot)."""
    robot = {"wam": WAM, "panda": PANDA}[request.param]
    tmp = tmp_path_factory.mktemp(robot.name)
    folder = extract(str(export_plant(tmp / "plant.fmu", 3, robot)), unzipdir=str(tmp / "x"))
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(str(robot.urdf), useFixedBase=True,
                             flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    yield robot, folder, client, body
    pybullet.disconnect(client)


def _inverse_dynamics(built, q, dq, ddq, gravity=(0.0, 0.0, -9.81)):
    _, _, client, body = built
    pybullet.setGravity(*gravity, physicsClientId=client)
    return np.array(pybullet.calculateInverseDynamics(body, q.tolist(), dq.tolist(), ddq.tolist(),
                                                      physicsClientId=client))


@pytest.mark.parametrize("gravity", [(0.0, 0.0, -9.81), (1.0, -2.0, -3.0)])
def test_its_dynamics_are_pybullets_inverse_dynamics(built, gravity):
    """On 12 states each plant reaches under random torques: one sub-step of h from (q, dq)
    gives dq' = dq + h ddq (semi-implicit Euler), and PyBullet's inverse dynamics of that ddq
    at (q, dq) is the torque applied."""
    robot, folder = built[:2]
    model = model_of(robot)
    rng = np.random.default_rng(17)
    n, h = len(robot.ready), 1e-3
    worst = 0.0
    for _ in range(12):
        q0 = rng.uniform(model.lower + 0.3, model.upper - 0.3)
        plant = Plant(folder, robot, q0=q0, gravity=gravity)
        gravity_torque = _inverse_dynamics(built, q0, np.zeros(n), np.zeros(n), gravity)
        for _ in range(30):  # some velocity, well inside the limits
            plant.set("tau", gravity_torque + rng.uniform(-0.1, 0.1, n) * model.peak_torque)
            plant.step(h)
        q, dq = plant.get("q"), plant.get("dq")
        assert np.linalg.norm(dq) > 1e-2  # a moving state
        tau = np.clip(gravity_torque + rng.uniform(-0.2, 0.2, n) * model.peak_torque,
                      -model.peak_torque, model.peak_torque)
        plant.set("tau", tau)
        plant.step(h)
        ddq = (plant.get("dq") - dq) / h
        assert np.allclose(plant.get("q"), q + h * plant.get("dq"), rtol=0, atol=1e-14)
        reference = _inverse_dynamics(built, q, dq, ddq, gravity)
        worst = max(worst, float(np.max(np.abs(reference - tau) / model.peak_torque)))
        plant.close()
    assert worst < 1e-6


def test_it_starts_at_rest_at_q0_and_reports_the_tcp(built):
    robot, folder = built[:2]
    model = model_of(robot)
    q0 = np.array(robot.ready) + 0.1
    plant = Plant(folder, robot, q0=q0)
    assert np.array_equal(plant.get("q"), q0) and not plant.get("dq").any()
    pos, quat = (np.array(v).ravel() for v in model.tcp_pose(q0))
    assert np.allclose(plant.get("tcp_position"), pos, atol=1e-12)
    assert np.allclose(plant.get("tcp_quaternion"), quat, atol=1e-12)
    plant.set("tau", _inverse_dynamics(built, q0, np.zeros(len(q0)), np.zeros(len(q0))))
    for _ in range(100):  # gravity compensated: it stays
        plant.step()
    assert np.abs(plant.get("q") - q0).max() < 1e-9
    plant.close()


def test_damping_and_a_push_at_the_tcp_move_it_as_the_pybullet_plant(built):
    """0.3 s under a push and a twist at the TCP with joint damping, each plant under
    gravity compensation of its own state: the joints within 1e-6 rad of the PyBullet plant's
    (the C model is tested closer in tests/test_plant_model.py)."""
    robot, folder = built[:2]
    model = model_of(robot)
    q0 = np.array(robot.ready)
    wrench = np.array([3.0, 5.0, -2.0, 0.0, 0.5, 0.0])
    plant = Plant(folder, robot, q0=q0, damping=0.05)
    plant.set("force", wrench[:3])
    plant.set("moment", wrench[3:])
    bullet = ArmPlant(q0=q0, joint_damping=0.05, robot=robot)
    bullet.push(robot.tool_link, wrench[:3], wrench[3:], start=0.0, duration=1.0)
    for _ in range(300):
        plant.set("tau", np.array(model.gravity(plant.get("q"))).ravel())
        plant.step()
        bullet.step(np.array(model.gravity(bullet.state()[0])).ravel())
    assert np.abs(plant.get("q") - bullet.state()[0]).max() < 1e-6
    assert np.abs(plant.get("q") - q0).max() > 0.01  # it was pushed
    plant.close()
    bullet.close()


def test_fmu_states_restore_and_serialize(built):
    robot, folder = built[:2]
    plant = Plant(folder, robot, q0=np.array(robot.ready))
    plant.set("tau", 1.0)
    plant.step()
    state = plant.fmu.getFMUState()
    time = plant.time
    for _ in range(50):
        plant.step()
    after = plant.get("q")
    data = plant.fmu.serializeFMUState(state)
    plant.fmu.setFMUState(plant.fmu.deserializeFMUState(data))
    plant.time = time
    for _ in range(50):
        plant.step()
    assert np.array_equal(plant.get("q"), after)
    bad = bytearray(data)
    bad[-8:] = np.array([np.nan]).tobytes()  # not finite: refused
    with pytest.raises(FMICallException):
        plant.fmu.deserializeFMUState(bytes(bad))
    with pytest.raises(FMICallException):
        plant.fmu.deserializeFMUState(bytes(data[:-1]))
    plant.close()


def test_strict_state_checks_refuse_and_change_nothing(built):
    robot, folder = built[:2]
    md = read_model_description(folder)
    fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=folder,
                    modelIdentifier=MODEL_IDENTIFIER, instanceName="plant")
    fmu.instantiate()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)  # before initialization
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    n, off, base = len(robot.ready), contract.offsets(len(robot.ready)), contract.SCALAR_BASE
    q = fmu.getFloat64([base + off["q"] + j for j in range(n)])
    for refs, values in (([base + off["q0"]], [0.5]),  # a parameter after initialization
                         ([base + off["q"]], [0.5]),  # an output
                         ([base + off["tau"]], [float("nan")]),  # not finite
                         ([7_777_777], [1.0])):  # no such variable
        with pytest.raises(FMICallException):
            fmu.setFloat64(refs, values)
    for time, step in ((0.5, 1e-3), (0.0, 0.0), (0.0, -1e-3), (0.0, 1e4)):
        with pytest.raises(FMICallException):
            fmu.doStep(time, step)
    assert fmu.getFloat64([base + off["q"] + j for j in range(n)]) == q
    fmu.terminate()
    fmu.freeInstance()


# -- --plant fmu: the runner ---------------------------------------------------------------
def _agreement_cases():
    return sorted(resources.shipped_scenarios())


@pytest.mark.parametrize("name", _agreement_cases())
def test_both_plants_give_the_same_run_on_every_shipped_scenario_without_contact(tmp_path, name):
    """The TCP path within 2 mm of PyBullet's and each obstacle's minimum clearance (TCP and
    whole arm) within 1 mm; the solid obstacles run as ghost spheres on the plant FMU, which is
    the same where the PyBullet run had no contact."""
    base = load(name)
    pybullet_run = run(base, output=tmp_path / "pybullet.mcap")
    if any(pybullet_run.contact_steps.values()):
        pytest.skip(f"{name}: the arm touches a solid obstacle, which the plant FMU does not model")
    ghosts = [f"obstacles[{k}].solid=false" for k, ob in enumerate(base.obstacles) if ob.solid]
    fmu_run = run(load(name, [*ghosts, 'plant.kind="fmu"']), output=tmp_path / "fmu.mcap")
    assert fmu_run.stop_reason == pybullet_run.stop_reason == "completed"
    assert fmu_run.plant == "fmu" and "plant FMU" in fmu_run.text()
    a, b = read(tmp_path / "pybullet.mcap"), read(tmp_path / "fmu.mcap")
    assert b.metadata["plant"] == "fmu"
    assert np.linalg.norm(a.ee_pos - b.ee_pos, axis=1).max() < 2e-3
    for name in pybullet_run.min_clearance:
        assert abs(pybullet_run.min_clearance[name] - fmu_run.min_clearance[name]) < 1e-3
        assert abs(pybullet_run.min_arm_clearance[name] - fmu_run.min_arm_clearance[name]) < 1e-3


def test_a_run_that_touches_an_obstacle_is_one_the_plants_disagree_on(tmp_path):
    """one_obstacle_solid: PyBullet's contact stops the flange; the ghost ball does not."""
    touched = run(load("one_obstacle_solid"), output=tmp_path / "pybullet.mcap")
    assert sum(touched.contact_steps.values()) > 0
    ghost = run(load("one_obstacle_solid", ["obstacles[0].solid=false", 'plant.kind="fmu"']),
                output=tmp_path / "fmu.mcap")
    assert ghost.min_arm_clearance["ball"] < touched.min_arm_clearance["ball"] - 5e-3


def _vic_run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "vic", *args], capture_output=True, text=True,
                          cwd=cwd)


def test_the_refusals_name_the_key(tmp_path):
    solid = _vic_run("run", "one_obstacle", "--plant", "fmu", "-o", "x.mcap", cwd=tmp_path)
    assert solid.returncode == 2 and "obstacles[0].solid" in solid.stderr
    assert "no contact" in solid.stderr and "Traceback" not in solid.stderr
    scenario = tmp_path / "pushed.toml"
    scenario.write_text(load("push").text.replace('link = "wam_tool"', 'link = "wam_link5"', 1)
                        + '\n[plant]\nkind = "fmu"\n')
    elbow = _vic_run("run", str(scenario), "-o", "x.mcap", cwd=tmp_path)
    assert elbow.returncode == 2 and "pushes[0].link" in elbow.stderr, elbow.stderr
    kind = _vic_run("run", "give_water", "--set", 'plant.kind="mujoco"', "-o", "x.mcap",
                    cwd=tmp_path)
    assert kind.returncode == 2 and "plant.kind" in kind.stderr
    gui = _vic_run("run", "give_water", "--plant", "fmu", "--gui", "-o", "x.mcap", cwd=tmp_path)
    assert gui.returncode == 2 and "--gui" in gui.stderr
    assert not (tmp_path / "x.mcap").exists()


SWEEP = """
name = "on_both"
base = "one_obstacle"
metrics = ["tracking_max_pos", "clearance.ball", "arm_clearance.ball"]
[set]
duration = 1.5
"obstacles[0].solid" = false
[[axes]]
key = "obstacles[0].position[1]"
values = [0.0, 0.04]
"""


def test_a_sweep_on_the_plant_fmu_gives_pybullets_table(tmp_path):
    """`[plant] kind = "fmu"` in a sweep file: every point on the plant FMU, the same metrics
    as on PyBullet; a sweep with points it cannot run (a solid ball) is refused when it is
    read, naming the point and the key."""
    from vic.sweeps import spec
    from vic.sweeps.run import sweep

    tables = {}
    for kind in ("pybullet", "fmu"):
        path = tmp_path / f"{kind}.toml"
        path.write_text(SWEEP + f'[plant]\nkind = "{kind}"\n')
        sweep(spec.load(path), tmp_path / kind, in_process=True, progress=False)
        tables[kind] = pq.read_table(tmp_path / kind / "results.parquet").to_pylist()
    for a, b in zip(*tables.values()):
        assert a["error"] == b["error"] == ""
        for metric in ("tracking_max_pos", "clearance.ball", "arm_clearance.ball"):
            assert abs(a[metric] - b[metric]) < 1e-9
    solid = tmp_path / "solid.toml"
    solid.write_text(SWEEP.replace('"obstacles[0].solid" = false', "") + '[plant]\nkind = "fmu"\n')
    with pytest.raises(spec.SweepError, match=r"obstacles\[0\]\.solid: the plant FMU models no"):
        spec.load(solid)
