"""The Panda's description (plant/panda.urdf) against its sources: link frames against Franka's
modified DH table written out here, limits against the specification, masses against Gaz et al.
(RA-L 2019), and vic's CasADi model of the URDF (TCP pose, Jacobian, g(q), M(q)) against
PyBullet's own kinematics and dynamics of the same file."""

import math

import numpy as np
import pybullet
import pytest

from vic.model.robots import PANDA, SHIPPED
from vic.model.arm import build_model

HP = math.pi / 2
# Franka's "Robot and interface specifications": (a_{i-1}, d_i, alpha_{i-1}), Craig's convention
DH = [(0, 0.333, 0), (0, 0, -HP), (0, 0.316, HP), (0.0825, 0, HP), (-0.0825, 0.384, -HP),
      (0, 0, HP), (0.088, 0, HP)]
FLANGE = 0.107  # m along z of frame 7
LOWER = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
UPPER = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
TORQUE = [87, 87, 87, 87, 12, 12, 12]
MASSES = [4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522]  # Gaz et al.
HAND = 0.73  # kg
TCP = 0.1034  # m from the flange along its z


def _craig(a, d, alpha, theta) -> np.ndarray:
    ca, sa, ct, st = math.cos(alpha), math.sin(alpha), math.cos(theta), math.sin(theta)
    return np.array([[ct, -st, 0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0, 0, 0, 1]])


def _dh_frames(q) -> list[np.ndarray]:
    """Frames 1..7, the flange and the TCP in the base frame, by the DH table alone."""
    frames, t = [], np.eye(4)
    for (a, d, alpha), qi in zip(DH, q):
        t = t @ _craig(a, d, alpha, qi)
        frames.append(t)
    flange = t @ _craig(0, FLANGE, 0, 0)
    hand = flange @ _craig(0, 0, 0, -math.pi / 4)
    return frames + [flange, hand @ _craig(0, TCP, 0, 0)]


@pytest.fixture(scope="module")
def panda():
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(str(PANDA.urdf), useFixedBase=True,
                             flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
    names = {pybullet.getJointInfo(body, j, physicsClientId=client)[12].decode(): j
             for j in range(pybullet.getNumJoints(body, physicsClientId=client))}
    yield client, body, names
    pybullet.disconnect(client)


@pytest.fixture(scope="module")
def configs():
    rng = np.random.default_rng(3)
    return rng.uniform(LOWER, UPPER, size=(25, 7))


@pytest.fixture(scope="module")
def model():
    return build_model(PANDA.urdf, PANDA.tool_link)


def _set(panda, q):
    client, body, _ = panda
    for j, qj in enumerate(q):
        pybullet.resetJointState(body, j, float(qj), 0.0, physicsClientId=client)


def _pose(panda, link):
    client, body, names = panda
    state = pybullet.getLinkState(body, names[link], computeForwardKinematics=True,
                                  physicsClientId=client)
    rot = np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    return np.array(state[4]), rot


def test_limits_and_torques_are_the_specification():
    chain = PANDA.chain
    assert [j.lower for j in chain.revolute] == LOWER
    assert [j.upper for j in chain.revolute] == UPPER
    assert list(PANDA.torque_limits) == TORQUE
    assert PANDA.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert set(SHIPPED) == {"wam", "panda"}


def test_masses_are_the_identification_and_the_hand():
    inertials = PANDA.chain.inertials
    links = [inertials[f"panda_link{i}"].mass for i in range(1, 8)]
    assert links == MASSES
    assert inertials["panda_hand"].mass == HAND
    assert sum(links) + HAND == pytest.approx(16.062 + 0.73, abs=1e-3)
    for name, inertial in inertials.items():  # physically feasible: triangle inequalities
        eig = np.linalg.eigvalsh(inertial.inertia)
        assert eig.min() > 0 and 2 * eig.max() <= eig.sum() + 1e-12, name


def test_link_frames_are_the_dh_table(panda, configs):
    for q in configs:
        _set(panda, q)
        reference = _dh_frames(q)
        links = [f"panda_link{i}" for i in range(1, 9)] + ["panda_tcp"]
        for link, frame in zip(links, reference):
            pos, rot = _pose(panda, link)
            assert np.allclose(pos, frame[:3, 3], atol=1e-6), link  # PyBullet: float32
            assert np.allclose(rot, frame[:3, :3], atol=1e-6), link


def _rotation(quat) -> np.ndarray:
    w, x, y, z = quat
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_the_casadi_link_frames_are_the_dh_table_to_rounding(configs, model):
    links = [j.child for j in model.chain.joints]
    assert links == [f"panda_link{i}" for i in range(1, 9)] + ["panda_hand", "panda_tcp"]
    for q in configs:
        frames = np.array(model.link_frames(q))
        reference = _dh_frames(q)
        reference = reference[:8] + [reference[7] @ _craig(0, 0, 0, -math.pi / 4), reference[8]]
        for k, frame in enumerate(reference):
            assert np.allclose(frames[:3, k], frame[:3, 3], atol=1e-12), links[k]
            assert np.allclose(_rotation(frames[3:, k]), frame[:3, :3], atol=1e-12), links[k]


def test_the_casadi_model_matches_pybullet(panda, configs, model):
    client, body, names = panda
    tcp = names[PANDA.tool_link]
    for q in configs:
        _set(panda, q)
        pos, quat = (np.array(v).ravel() for v in model.tcp_pose(q))
        ref_pos, ref_rot = _pose(panda, PANDA.tool_link)
        assert np.allclose(pos, ref_pos, atol=1e-6)
        assert np.allclose(_rotation(quat), ref_rot, atol=1e-6)
        zero = [0.0] * 7
        lin, ang = pybullet.calculateJacobian(body, tcp, [0, 0, 0], list(q), zero, zero,
                                              physicsClientId=client)
        assert np.allclose(np.array(model.jacobian(q)), np.vstack([lin, ang]), atol=1e-9)
        gravity = pybullet.calculateInverseDynamics(body, list(q), zero, zero,
                                                    physicsClientId=client)
        assert np.allclose(np.array(model.gravity(q)).ravel(), gravity, atol=1e-9)
        mass = np.array(pybullet.calculateMassMatrix(body, list(q), physicsClientId=client))
        assert np.allclose(np.array(model.mass_matrix(q)), mass, atol=1e-9)


def test_the_ready_pose_is_inside_the_limits_and_holds_the_hand_down(model):
    q = np.array(PANDA.ready)
    assert np.all((q > LOWER) & (q < UPPER))
    _, quat = (np.array(v).ravel() for v in model.tcp_pose(q))
    assert _rotation(quat)[2, 2] == pytest.approx(-1, abs=1e-9)  # the TCP's z points down


def test_the_panda_plant_holds_still_under_the_models_gravity_compensation(model):
    from vic.plant.arm import ArmPlant

    q0 = np.array(PANDA.ready) + 0.2
    with ArmPlant(robot=PANDA, q0=q0) as plant:
        assert plant.joint_names == PANDA.joint_names and plant.n == 7
        for _ in range(2000):  # 2 s at 1 kHz
            plant.step(np.array(model.gravity(plant.state()[0])).ravel())
        q, dq = plant.state()
    assert np.abs(q - q0).max() < 1e-4 and np.abs(dq).max() < 1e-4
    with ArmPlant(robot=PANDA, q0=q0) as plant:  # and without it, it falls
        for _ in range(500):
            plant.step(np.zeros(7))
        assert np.abs(plant.state()[0] - q0).max() > 0.05


@pytest.fixture(scope="module")
def panda_fmus(tmp_path_factory):
    from vic.controller.export import export
    from vic.demos.give_water import demonstrations
    from vic.learning.fit import fit_schedule
    from vic.learning.schedule import save

    tmp = tmp_path_factory.mktemp("panda")
    schedule = save(fit_schedule(demonstrations(5, seed=0)), tmp / "s.vics")
    return {fmi: export(schedule, tmp / f"panda{fmi}.fmu", fmi, robot=PANDA) for fmi in (3, 2)}


@pytest.mark.parametrize("fmi", [3, 2])
def test_the_panda_fmu_is_pybullets_inverse_dynamics_in_mode_0(panda_fmus, panda, configs,
                                                              fmi):
    """The Panda's own controller FMU (its C generated from panda.urdf), loaded by FMPy."""
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    from fmu_driver import Driver

    assert validate_fmu(str(panda_fmus[fmi])) == []
    md = read_model_description(panda_fmus[fmi])
    assert "Franka Emika Panda" in md.description and "panda_joint7" in md.description
    from vic.controller.contract import token

    assert (md.instantiationToken if fmi == 3 else md.guid) == token(PANDA) != token()
    starts = [v.start for v in md.modelVariables if v.name.startswith("torque_limit")]
    assert " ".join(map(str, starts)).replace(".0", "").split() == \
        ["87", "87", "87", "87", "12", "12", "12"]
    client, body, names = panda
    fmu = Driver(panda_fmus[fmi], fmi).initialize(mode=0)
    try:
        for q in configs[:10]:
            fmu.set("q", q)
            fmu.set("dq", np.zeros(7))
            ref = np.array(pybullet.calculateInverseDynamics(body, list(q), [0.0] * 7, [0.0] * 7,
                                                             physicsClientId=client))
            free = np.abs(ref) < TORQUE  # below the torque limits the FMU applies
            assert np.allclose(fmu.get("tau")[free], ref[free], atol=1e-6)
            _set(panda, q)
            assert np.allclose(fmu.get("ee_pos"), _pose(panda, PANDA.tool_link)[0], atol=1e-6)
    finally:
        fmu.free()
