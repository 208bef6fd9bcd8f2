"""The controller FMU through real FMI importers: FMPy (FMI 3 and 2) and libcosim (FMI 2)."""

from pathlib import Path

import numpy as np
import pybullet
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu
from fmu_driver import Driver
from scipy.spatial.transform import Rotation

from vic.controller.export import export
from vic.demos.give_water import demonstrations
from vic.learning.fit import FitOptions, fit_schedule
from vic.learning.schedule import load, save
from vic.model import robot as description

FMI = (3, 2)
NO_LIMITS = {"torque_limit": [1e6] * 7, "torque_rate_limit": 1e9}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fmu")
    demos = demonstrations(20, seed=0)
    schedule = save(fit_schedule(demos), tmp / "a.vics")
    other = save(fit_schedule(demos, FitOptions(period=0.05, r=2,
                                                position_range=(300.0, 600.0))), tmp / "b.vics")
    fmus = {fmi: export(schedule, tmp / f"controller{fmi}.fmu", fmi) for fmi in FMI}
    return {"schedule": schedule, "other": other, **fmus}


def _random_state(rng):
    lower = np.array([-2.6, -2.0, -2.8, -0.9, -4.76, -1.6, -3.0])
    upper = np.array([2.6, 2.0, 2.8, 3.1, 1.24, 1.6, 3.0])
    return rng.uniform(lower, upper), rng.normal(0, 0.3, 7)


@pytest.mark.parametrize("fmi", FMI)
def test_fmpy_validate_reports_nothing(files, fmi):
    import zipfile

    import fmpy

    assert validate_fmu(str(files[fmi])) == []
    folder = fmpy.platform_tuple if fmi == 3 else fmpy.platform  # FMPy names the platform
    binary = f"binaries/{folder}/vic_controller{fmpy.sharedLibraryExtension}"
    assert binary in zipfile.ZipFile(files[fmi]).namelist()


@pytest.mark.parametrize("fmi", FMI)
def test_mode0_is_pybullet_inverse_dynamics(files, fmi, bullet):
    client, robot, _ = bullet
    rng = np.random.default_rng(fmi)
    fmu = Driver(files[fmi], fmi).initialize(mode=0)
    for _ in range(20):
        q, dq = _random_state(rng)
        fmu.set("q", q)
        fmu.set("dq", dq)
        ref = pybullet.calculateInverseDynamics(robot, q.tolist(), [0.0] * 7, [0.0] * 7,
                                                physicsClientId=client)
        tau = fmu.get("tau")
        limited = np.abs(ref) >= plant_limits()
        assert np.allclose(tau[~limited], np.array(ref)[~limited], atol=1e-6)
        for j, qj in enumerate(q):
            pybullet.resetJointState(robot, j, float(qj), 0.0, physicsClientId=client)
        tool = pybullet.getLinkState(robot, 7, computeForwardKinematics=True,
                                     physicsClientId=client)
        assert np.allclose(fmu.get("ee_pos"), tool[4], atol=1e-6)
        assert np.allclose(fmu.get("wrench"), 0) and np.allclose(fmu.get("tau_null"), 0)
    fmu.free()


def plant_limits():
    from vic.controller.contract import by_name
    return np.array(by_name()["torque_limit"].start)


@pytest.mark.parametrize("fmi", FMI)
def test_mode1_torque_is_jacobian_transpose_wrench(files, fmi, bullet):
    client, robot, _ = bullet
    rng = np.random.default_rng(10 + fmi)
    fmu = Driver(files[fmi], fmi).initialize(mode=1, **NO_LIMITS)
    for _ in range(20):
        q, dq = _random_state(rng)
        fmu.set("q", q)
        fmu.set("dq", dq)
        tau, wrench, tau_null = fmu.get("tau"), fmu.get("wrench"), fmu.get("tau_null")
        for j, qj in enumerate(q):
            pybullet.resetJointState(robot, j, float(qj), 0.0, physicsClientId=client)
        lin, ang = pybullet.calculateJacobian(robot, 7, [0.0] * 3, q.tolist(), [0.0] * 7,
                                              [0.0] * 7, physicsClientId=client)
        jac = np.vstack([lin, ang])
        g = pybullet.calculateInverseDynamics(robot, q.tolist(), [0.0] * 7, [0.0] * 7,
                                              physicsClientId=client)
        assert np.allclose(tau - g - tau_null, jac.T @ wrench, atol=1e-6 * max(1, abs(wrench).max()))
        # tau_null = (I - J^T J^T+) tau_0 makes no TCP force: J^T+ tau_null = 0, i.e. J tau_null = 0.
        assert np.allclose(jac @ tau_null, 0, atol=1e-9)
    fmu.free()


# -- mode 2 against the paper's equations written out here ---------------------------
def _interpolate(schedule, t):
    """The schedule at time t: linear, the quaternion on the nearer cover, normalised."""
    k = int(np.clip(np.searchsorted(schedule.t, t, side="right") - 1, 0, len(schedule.t) - 2))
    w = np.clip((t - schedule.t[k]) / (schedule.t[k + 1] - schedule.t[k]), 0, 1)
    mix = lambda a: a[k] + w * (a[k + 1] - a[k])  # noqa: E731
    qa, qb = schedule.ref_quat[k], schedule.ref_quat[k + 1]
    qb = -qb if qa @ qb < 0 else qb
    quat = qa + w * (qb - qa)
    return mix(schedule.ref_pos), quat / np.linalg.norm(quat), mix(schedule.ref_vel), \
        mix(schedule.kp), mix(schedule.kd)


def _escape(r, null_pos, last):
    """The escape of docs/fmu.md by hand: direction u and weight b for one obstacle."""
    n = r / np.linalg.norm(r)
    share = null_pos @ n
    w = last if last @ last >= 0.5 else last + share + np.array([0.2e-3, 0.4e-3, 1e-3])
    across = np.eye(3) - np.outer(n, n)
    v = across @ null_pos @ across @ w
    s = np.clip(np.linalg.norm(share) / 0.5, 0, 1)
    return v / np.sqrt(v @ v + 1e-18), 1 - (10 * s**3 - 15 * s**4 + 6 * s**5)


def paper_law(model, schedule, t, q, dq, obstacles, par, escape=None):
    """Eqs. (15)-(26) and the joint null-space term of Eqs. (3) and (10), with numpy; with
    `escape` (the last step's directions, one per obstacle), vic's escape (docs/fmu.md)."""
    ref_pos, ref_quat, ref_vel, kp, kd = _interpolate(schedule, t)
    pos, quat = (np.array(v).ravel() for v in model.tcp_pose(q))
    jac, g = np.array(model.jacobian(q)), np.array(model.gravity(q)).ravel()
    err_rot = (Rotation.from_quat(ref_quat, scalar_first=True)
               * Rotation.from_quat(quat, scalar_first=True).inv())
    xyzw = err_rot.as_quat()  # scipy returns w >= 0 ... up to sign: fix it here
    xyzw = -xyzw if xyzw[3] < 0 else xyzw
    e = np.concatenate([ref_pos - pos, 2 * xyzw[:3]])
    twist = jac @ dq
    de = ref_vel - twist
    om, om_pinv = schedule.omega, schedule.omega_pinv
    kp_lat, kd_lat = om_pinv @ kp @ om, om_pinv @ kd @ om  # Eq. (16)
    nu = kp_lat @ (om_pinv @ e) + kd_lat @ (om_pinv @ de)  # Eq. (15), x_d - x = Omega^+ e
    f_comp = np.concatenate([par["null_stiffness_pos"] * e[:3] + par["null_damping_pos"] * de[:3],
                             par["null_stiffness_ori"] * e[3:] + par["null_damping_ori"] * de[3:]])
    # Eq. (20), plus the damping vic adds
    keep, push, lambdas, alphas, directions = 1.0, np.zeros(3), [], [], []
    null_pos = (np.eye(6) - om @ om_pinv)[:3, :3]
    for k, (centre, radius) in enumerate(obstacles):
        r = pos - centre
        s = np.clip((np.linalg.norm(r) - radius) / par["avoid_distance"], 0, 1)
        lam = 1 - (10 * s**3 - 15 * s**4 + 6 * s**5)  # Eq. (22), paper-notes.md
        v_a = (twist[:3] @ r) / (r @ r) * r  # Eq. (25)
        sign = np.sign((r / np.linalg.norm(r)) @ v_a)
        alpha = 1.0 if sign <= 0 else 0.0  # Eq. (24), sign(0): avoidance on
        away = r / np.linalg.norm(r)  # Eq. (21)
        if escape is not None:
            u, b = _escape(r, null_pos, escape[k])
            away = away * (1 - b) + b * u
            directions.append(u if lam > 0 else np.zeros(3))
        push += par["k_avoid"] * away * lam * alpha
        keep *= 1 - lam
        lambdas.append(lam)
        alphas.append(alpha)
    f_null = np.concatenate([f_comp[:3] * keep + push, f_comp[3:]])  # Eq. (26)
    wrench = om @ nu + (np.eye(6) - om @ om_pinv) @ f_null  # Eqs. (17)-(19)
    mu = np.exp(-4 * q[5] ** 2)  # Eq. (10)
    tau0 = -par["self_motion_damping"] * dq - par["self_motion_decay"] * READY_INERTIA * dq
    tau0[[4, 6]] -= par["wrist_damping"] * mu * 2 * dq[[4, 6]]
    tau_null = (np.eye(7) - jac.T @ np.linalg.pinv(jac.T)) @ tau0  # Eq. (3)
    tau = g + jac.T @ wrench + tau_null
    return {"tau": tau, "wrench": wrench, "tau_null": tau_null,
            "lambda": np.array(lambdas), "alpha": np.array(alphas), "escape": directions}


PARAMS = {"null_stiffness_pos": 30.0, "null_stiffness_ori": 0.5, "null_damping_pos": 7.0,
          "null_damping_ori": 0.02, "k_avoid": 20.0,
          "avoid_distance": 0.1, "wrist_damping": 0.5, "self_motion_damping": 0.5,
          "self_motion_decay": 3.0}


def _ready_inertia() -> np.ndarray:
    """(7,) the diagonal of PyBullet's M at the WAM's ready pose (the self-motion's decay)."""
    client = pybullet.connect(pybullet.DIRECT)
    try:
        robot = pybullet.loadURDF(str(description.URDF_PATH), useFixedBase=True,
                                  flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
        return np.diag(pybullet.calculateMassMatrix(robot, list(description.READY),
                                                    physicsClientId=client))
    finally:
        pybullet.disconnect(client)


READY_INERTIA = _ready_inertia()


@pytest.mark.parametrize("fmi", FMI)
@pytest.mark.parametrize("n_obstacles", [0, 1, 3])
@pytest.mark.parametrize("escape", [False, True])
def test_mode2_equals_the_papers_equations(files, fmi, n_obstacles, escape, model):
    """The paper's law (avoid_escape off) and vic's self-motion decay; with the escape, that
    plus the escape written out by hand, its directions carried from step to step."""
    schedule = load(files["schedule"])
    rng = np.random.default_rng(100 * fmi + n_obstacles)
    fmu = Driver(files[fmi], fmi).initialize(mode=2, time_scaling=False, avoid_escape=escape,
                                             avoid_arm=False, **NO_LIMITS, **PARAMS)
    last = [np.zeros(3)] * n_obstacles
    for step in range(12):
        q, dq = _random_state(rng)
        pos, _ = (np.array(v).ravel() for v in model.tcp_pose(q))
        obstacles = []
        for k in range(n_obstacles):  # around the TCP, inside the avoidance shell
            radius = rng.uniform(0.03, 0.08)
            direction = rng.normal(size=3)
            centre = pos + direction / np.linalg.norm(direction) * (radius + rng.uniform(0, 0.12))
            obstacles.append((centre, radius))
        active = np.zeros(8, bool)
        active[:n_obstacles] = True
        for axis, name in enumerate("xyz"):
            fmu.set(f"obstacle.{name}", [o[0][axis] for o in obstacles] + [0.0] * (8 - n_obstacles))
        fmu.set("obstacle.radius", [o[1] for o in obstacles] + [0.05] * (8 - n_obstacles))
        fmu.set("obstacle.active", active)
        fmu.set("q", q)
        fmu.set("dq", dq)
        expected = paper_law(model, schedule, fmu.get("phase")[0], q, dq, obstacles, PARAMS,
                             last if escape else None)
        last = expected["escape"]
        for name in ("tau", "wrench", "tau_null"):
            assert np.allclose(fmu.get(name), expected[name], rtol=0, atol=1e-9), name
        assert np.allclose(fmu.get("lambda")[:n_obstacles], expected["lambda"], atol=1e-9)
        assert np.allclose(fmu.get("alpha")[:n_obstacles], expected["alpha"], atol=1e-9)
        assert np.all(fmu.get("lambda")[n_obstacles:] == 0)
        fmu.step(0.037)  # move the phase between schedule samples
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
@pytest.mark.parametrize("mode, null_space", [(0, 0), (1, 0), (2, 0), (1, 1), (2, 1)])
def test_directional_derivatives_equal_finite_differences(files, fmi, mode, null_space):
    rng = np.random.default_rng(7 + mode)
    fmu = Driver(files[fmi], fmi).initialize(mode=mode, null_space=null_space, **NO_LIMITS)
    fmu.set("obstacle.active", [True] + [False] * 7)
    fmu.set("obstacle.x", [0.5] + [0.0] * 7)
    for _ in range(3):
        q, dq = _random_state(rng)
        for known, point in (("q", q), ("dq", dq)):
            seed = rng.normal(size=7)
            fmu.set("q", q)
            fmu.set("dq", dq)
            analytic = fmu.dtau(known, seed)
            h, taus = 1e-6, []
            for sign in (1, -1):
                fmu.set(known, point + sign * h * seed)
                taus.append(fmu.get("tau"))
            fmu.set(known, point)
            numeric = (taus[0] - taus[1]) / (2 * h)
            assert np.allclose(analytic, numeric, rtol=1e-5, atol=1e-5 * max(1, abs(numeric).max()))
    fmu.free()


def _observe(fmu):
    return np.concatenate([fmu.get(name) for name in ("tau", "phase", "wrench", "tank_energy",
                                                      "port_power")])


def _trace(fmu, steps, rng_seed):
    rng = np.random.default_rng(rng_seed)
    out = []
    for _ in range(steps):
        fmu.set("q", np.array(description.HOME) + rng.normal(0, 0.05, 7))
        fmu.set("dq", rng.normal(0, 0.1, 7))
        out.append(_observe(fmu))
        fmu.step(0.001)
    return np.array(out)


# the paper's controller, and the one past it: a small energy tank (its valve acts), the
# dynamic projector, and an obstacle at the TCP (the escape directions are state too)
PAST_PAPER = {"passivity": 1, "null_space": 1, "tank_initial": 0.012, "tank_min": 0.01,
              "tank_max": 0.05, "tank_valve": 0.005}


@pytest.mark.parametrize("fmi", FMI)
@pytest.mark.parametrize("past_paper", (False, True))
def test_state_get_set_and_serialization_continue_bit_identically(files, fmi, past_paper):
    fmu = Driver(files[fmi], fmi).initialize(mode=2, **(PAST_PAPER if past_paper else {}))
    if past_paper:
        fmu.set("q", np.array(description.HOME))
        fmu.set("obstacle.x", [fmu.get("ee_pos")[0] + 0.06] + [0.0] * 7)
        fmu.set("obstacle.y", [fmu.get("ee_pos")[1]] + [0.0] * 7)
        fmu.set("obstacle.z", [fmu.get("ee_pos")[2]] + [0.0] * 7)
        fmu.set("obstacle.active", [True] + [False] * 7)
    _trace(fmu, 50, 1)
    if past_paper:
        assert fmu.get("tank_energy")[0] != PAST_PAPER["tank_initial"]
        assert fmu.get("lambda")[0] > 0
    state = fmu.get_state()
    blob = fmu.serialize(state)
    time = fmu.time
    first = _trace(fmu, 50, 2)
    fmu.set_state(state)
    fmu.time = time
    assert _trace(fmu, 50, 2).tobytes() == first.tobytes()
    fmu.set_state(fmu.deserialize(blob))
    fmu.time = time
    assert _trace(fmu, 50, 2).tobytes() == first.tobytes()
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_two_instances_with_different_schedules_do_not_interfere(files, fmi):
    def alone(schedule):
        fmu = Driver(files[fmi], fmi).initialize(mode=1, schedule=schedule)
        trace = _trace(fmu, 200, 3)
        fmu.free()
        return trace

    ref_a, ref_b = alone(""), alone(str(files["other"]))
    assert not np.array_equal(ref_a, ref_b)
    a = Driver(files[fmi], fmi, "a").initialize(mode=1)
    b = Driver(files[fmi], fmi, "b", unzipped=a.dir).initialize(mode=1,
                                                                  schedule=str(files["other"]))
    rows_a, rows_b = [], []
    rng_a, rng_b = np.random.default_rng(3), np.random.default_rng(3)
    for _ in range(200):  # interleaved, step by step
        for fmu, rng, rows in ((a, rng_a, rows_a), (b, rng_b, rows_b)):
            fmu.set("q", np.array(description.HOME) + rng.normal(0, 0.05, 7))
            fmu.set("dq", rng.normal(0, 0.1, 7))
            rows.append(_observe(fmu))
            fmu.step(0.001)
    assert np.array(rows_a).tobytes() == ref_a.tobytes()
    assert np.array(rows_b).tobytes() == ref_b.tobytes()
    a.free()
    b.free()


@pytest.mark.parametrize("fmi", FMI)
def test_a_nan_input_gives_an_error_status(files, fmi):
    fmu = Driver(files[fmi], fmi).initialize(mode=1)
    fmu.set("q", description.HOME)
    before = fmu.get("tau")
    q = np.array(description.HOME)
    q[2] = np.nan
    with pytest.raises(FMICallException):
        fmu.set("q", q)
    with pytest.raises(FMICallException):
        fmu.set("dq", [np.inf] * 7)
    assert np.array_equal(fmu.get("tau"), before)  # the bad values were not taken
    assert any(status == 3 and "refused" in msg and "q[3]" in msg
               for status, _, msg in fmu.messages)
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_strict_state_machine_and_argument_checks(files, fmi):
    fmu = Driver(files[fmi], fmi)
    with pytest.raises(FMICallException):
        fmu.step(0.001)  # before initialization
    fmu.initialize(mode=1)
    with pytest.raises(FMICallException):
        fmu.set("mode", 2)  # a fixed parameter after initialization
    with pytest.raises(FMICallException):
        fmu.fmu.doStep(5.0, 0.001)  # not the FMU's time
    with pytest.raises(FMICallException):
        fmu.fmu.doStep(0.0, -0.001)
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_bad_schedule_parameter_fails_initialization(files, fmi, tmp_path):
    bad = tmp_path / "bad.vics"
    bad.write_text("vic-schedule 2\nmeta {}\nomega 6 2 1 2\n")
    fmu = Driver(files[fmi], fmi)
    with pytest.raises(FMICallException):
        fmu.initialize(schedule=str(bad))
    assert any("bad.vics: line 3" in msg for _, _, msg in fmu.messages)


@pytest.mark.parametrize("fmi", FMI)
def test_a_controller_that_fails_initialization_leaves_no_extracted_fmu(files, fmi, tmp_path,
                                                                        monkeypatch):
    import tempfile

    from vic.cosim.fmu import ControllerError, FmuController

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    bad = tmp_path / "bad.vics"
    bad.write_text("vic-schedule 2\nmeta {}\nomega 6 2 1 2\n")
    with pytest.raises(ControllerError, match="bad.vics: line 3"):
        FmuController(files[fmi], fmi, {"schedule": str(bad)})
    assert [p.name for p in tmp_path.iterdir()] == ["bad.vics"]


@pytest.mark.parametrize("fmi", FMI)
def test_log_categories_are_honoured(files, fmi):
    fmu = Driver(files[fmi], fmi)
    fmu.fmu.setDebugLogging(True, ["logStatusError"])
    fmu.fmu.setDebugLogging(False, ["logEvents"])
    fmu.initialize(mode=1)
    assert not any(cat == "logEvents" for _, cat, _ in fmu.messages)  # schedule load is silent
    with pytest.raises(FMICallException):
        fmu.set("q", [np.nan] * 7)
    assert [cat for _, cat, _ in fmu.messages] == ["logStatusError"]
    with pytest.raises(FMICallException):
        fmu.fmu.setDebugLogging(True, ["logEverything"])
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_saturation_and_rate_limit(files, fmi):
    fmu = Driver(files[fmi], fmi).initialize(mode=1, torque_limit=[5.0] * 7,
                                             torque_rate_limit=100.0)
    fmu.set("q", np.array(description.HOME) + 0.3)  # far from the reference: large torques
    tau = fmu.get("tau")
    assert np.all(np.abs(tau) <= 5.0) and fmu.get("saturated")[0]
    fmu.step(0.001)
    fmu.set("q", np.array(description.HOME) - 0.3)
    assert np.all(np.abs(fmu.get("tau") - tau) <= 100.0 * 0.001 + 1e-12)
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_time_scaling_and_pause(files, fmi):
    fmu = Driver(files[fmi], fmi).initialize(mode=1)
    fmu.set("q", description.HOME)  # far from the schedule's start: large error, slow phase
    for _ in range(100):
        fmu.step(0.001)
    slow = fmu.get("phase")[0]
    assert 0 < slow < 0.1 * 0.1
    fmu.set("pause", True)
    for _ in range(100):
        fmu.step(0.001)
    assert fmu.get("phase")[0] == slow
    fmu.free()
    off = Driver(files[fmi], fmi).initialize(mode=1, time_scaling=False)
    off.set("q", description.HOME)
    for _ in range(100):
        off.step(0.001)
    assert off.get("phase")[0] == pytest.approx(0.1)
    off.free()


@pytest.mark.parametrize("fmi", FMI)
def test_online_stiffness_equals_the_schedules_at_the_samples(files, fmi):
    schedule = load(files["schedule"])
    for online in (False, True):
        fmu = Driver(files[fmi], fmi).initialize(mode=1, online_stiffness=online,
                                                 time_scaling=False)
        fmu.set("q", description.HOME)
        for _ in range(3):
            for _ in range(100):  # to the next sample, t = 0.1 s apart
                fmu.step(0.001)
            k = int(round(fmu.get("phase")[0] / 0.1))
            assert np.allclose(fmu.get("stiffness_pos").reshape(3, 3), schedule.kp[k, :3, :3],
                               rtol=1e-6), online
            assert np.allclose(fmu.get("stiffness_ori").reshape(3, 3), schedule.kp[k, 3:, 3:],
                               rtol=1e-6), online
        fmu.free()


def test_libcosim_runs_the_fmi2_fmu(files):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    from vic.controller.contract import offsets
    from vic.model.arm import build_model

    off = offsets()
    execution = CosimExecution.from_step_size(step_size=int(1e6))  # 1 ms in ns
    slave = execution.add_local_slave(CosimLocalSlave(fmu_path=str(files[2]),
                                                      instance_name="vic"))
    q = np.array([0.2, -1.0, 0.3, 1.8, 0.1, 0.4, 0.2])
    execution.integer_initial_value(slave, off["mode"], 0)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    manipulator = CosimManipulator.create_override()
    execution.add_manipulator(manipulator)
    manipulator.slave_real_values(slave, [off["q"] + j for j in range(7)], q.tolist())
    assert execution.step(5)
    tau = np.array(observer.last_real_values(slave, [off["tau"] + j for j in range(7)]))
    assert np.allclose(tau, np.array(build_model().gravity(q)).ravel(), atol=1e-9)
    ee = np.array(observer.last_real_values(slave, [off["ee_pos"] + j for j in range(3)]))
    assert np.allclose(ee, np.array(build_model().tcp_pose(q)[0]).ravel(), atol=1e-12)


@pytest.mark.parametrize("fmi", FMI)
def test_fmpy_compile_rebuilds_the_binary_from_the_shipped_sources(files, fmi, tmp_path, model):
    import shutil
    import subprocess
    import sys
    import zipfile

    rebuilt = tmp_path / f"rebuilt{fmi}.fmu"
    with zipfile.ZipFile(files[fmi]) as src, zipfile.ZipFile(rebuilt, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    assert shutil.which("cmake"), "fmpy compile needs cmake"
    fmpy = Path(sys.executable).with_name("fmpy")
    result = subprocess.run([str(fmpy), "compile", str(rebuilt)], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    fmu = Driver(rebuilt, fmi).initialize(mode=0)
    q = np.array([0.3, -0.4, 0.2, 1.1, 0.5, -0.6, 0.7])
    fmu.set("q", q)
    assert np.allclose(fmu.get("tau"), np.array(model.gravity(q)).ravel(), atol=1e-12)
    fmu.free()


def test_the_binary_does_not_depend_on_the_schedule(files, tmp_path):
    import zipfile

    other = export(files["other"], tmp_path / "other.fmu", 3)
    binaries = []
    for path in (files[3], other):
        with zipfile.ZipFile(path) as fmu:
            binaries.append(fmu.read("binaries/x86_64-linux/vic_controller.so"))
            names = fmu.namelist()
    assert binaries[0] == binaries[1]
    assert {"resources/schedule.vics", "sources/buildDescription.xml",
            "sources/controller.c", "sources/generated/vic_law.c"} <= set(names)


@pytest.mark.parametrize("fmi", FMI)
def test_a_waiting_reference_has_no_velocity(files, fmi, model):
    """Eq. (14)'s rate scales the reference velocity: paused, the K_D term sees v_d = 0."""
    schedule = load(files["schedule"])
    q = np.array(description.READY) + 0.05
    dq = np.full(7, 0.1)
    for pause in (True, False):
        fmu = Driver(files[fmi], fmi).initialize(mode=1, time_scaling=False, **NO_LIMITS)
        fmu.set("q", q)
        fmu.set("dq", dq)
        fmu.set("pause", pause)
        fmu.step(0.2)  # phase: 0 when paused, 0.2 s otherwise
        ref_pos, ref_quat, ref_vel, kp, kd = _interpolate(schedule, fmu.get("phase")[0])
        pos, quat = (np.array(v).ravel() for v in model.tcp_pose(q))
        xyzw = (Rotation.from_quat(ref_quat, scalar_first=True)
                * Rotation.from_quat(quat, scalar_first=True).inv()).as_quat()
        xyzw = -xyzw if xyzw[3] < 0 else xyzw
        e = np.concatenate([ref_pos - pos, 2 * xyzw[:3]])
        twist = np.array(model.jacobian(q)) @ dq
        expected = kp @ e + kd @ ((0.0 if pause else 1.0) * ref_vel - twist)
        assert fmu.get("phase")[0] == (0.0 if pause else pytest.approx(0.2))
        assert np.allclose(fmu.get("wrench"), expected, atol=1e-9), pause
        fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_the_runners_fmu_keeps_a_bounded_log(files, fmi):
    """A run that saturates every step logs a message every step: the runner keeps the latest
    MESSAGES_KEPT and counts the rest."""
    from vic.cosim.fmu import MESSAGES_KEPT, FmuController

    controller = FmuController(files[fmi], fmi, {"torque_limit": [0.01] * 7})
    try:
        controller.joint_state[:] = np.r_[0.0, 0.4, 0.0, 2.2, 0.0, -1.0, 0.0, np.zeros(7)]
        steps = 3 * MESSAGES_KEPT
        for k in range(steps):
            controller.evaluate()
            assert controller.saturated
            controller.do_step(k * 1e-3, 1e-3)
        assert len(controller.messages) == MESSAGES_KEPT
        assert controller.messages.dropped >= steps - MESSAGES_KEPT
        assert "torque limited" in controller.messages[-1]
    finally:
        controller.close()


@pytest.mark.parametrize("fmi", FMI)
def test_a_state_set_right_after_instantiation_continues_bit_identically(files, fmi):
    """As fmusim does with an initial state file: instantiate, set the state, step on."""
    first = Driver(files[fmi], fmi).initialize(mode=2)
    _trace(first, 30, 1)
    state = first.get_state()
    blob = first.serialize(state)
    time = first.time
    expected = _trace(first, 30, 2)
    fresh = Driver(files[fmi], fmi)  # instantiated, nothing else
    fresh.set_state(fresh.deserialize(blob))
    fresh.time = time
    assert _trace(fresh, 30, 2).tobytes() == expected.tobytes()
    first.free()
    fresh.free()


@pytest.mark.parametrize("fmi", FMI)
def test_an_out_of_range_mode_is_refused_when_set(files, fmi):
    fmu = Driver(files[fmi], fmi)
    fmu.fmu.enterInitializationMode() if fmi == 3 else (fmu.fmu.setupExperiment(startTime=0.0),
                                                      fmu.fmu.enterInitializationMode())
    for bad in (5, -1, 3):
        with pytest.raises(FMICallException):
            fmu.set("mode", bad)
        assert fmu.messages[-1][2] == f"mode = {bad} refused: expected 0 to 2"
    assert fmu.get("mode")[0] == 1  # unchanged
    fmu.get("tau")  # the outputs still evaluate (this crashed with mode = -1)
    fmu.fmu.exitInitializationMode()
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_a_damaged_serialized_state_is_refused(files, fmi):
    fmu = Driver(files[fmi], fmi).initialize(mode=1)
    state = fmu.get_state()
    blob = fmu.serialize(state)
    deserialize = fmu.deserialize
    for bad in (blob[:-1], blob[:20], b"x" + blob[1:], blob + b"\0"):
        with pytest.raises(FMICallException):
            deserialize(bad)
    flipped = bytearray(blob)
    flipped[-8:] = b"\xff" * 8  # the machine state (and what follows it) garbled
    with pytest.raises(FMICallException):
        deserialize(bytes(flipped))
    assert "not a state of this FMU" in fmu.messages[-1][2]
    fmu.free()


@pytest.mark.parametrize("fmi", FMI)
def test_model_description_units_ranges_and_experiment(files, fmi):
    """Every physical variable has a unit whose BaseUnit is in SI; the mode has its range;
    the default experiment ends with the schedule."""
    import xml.etree.ElementTree as ET
    import zipfile

    root = ET.fromstring(zipfile.ZipFile(files[fmi]).read("modelDescription.xml"))
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.iter("Unit")}
    assert units["N"] == {"kg": "1", "m": "1", "s": "-2"}
    assert units["N.m/rad"] == {"kg": "1", "m": "2", "s": "-2", "rad": "-1"}
    real = "Float64" if fmi == 3 else "Real"
    assert {e.get("unit") for e in root.iter(real)} - {None} <= set(units)
    names = ({v.get("name"): v.find(real) for v in root.iter("ScalarVariable")} if fmi == 2
             else {v.get("name"): v for v in root.iter(real)})
    for name in ("force", "moment") if fmi == 3 else ("force[1]", "moment[3]"):
        assert names[name].get("unit") == ("N" if name.startswith("force") else "N.m")
    mode = (next(v for v in root.iter("Int32") if v.get("name") == "mode") if fmi == 3 else
            next(v for v in root.iter("ScalarVariable") if v.get("name") == "mode").find("Integer"))
    assert (mode.get("min"), mode.get("max")) == ("0", "2")
    experiment = root.find("DefaultExperiment")
    assert float(experiment.get("stopTime")) == pytest.approx(load(files["schedule"]).t[-1])


@pytest.mark.parametrize("fmi", FMI)
def test_errors_are_logged_with_logging_off(files, fmi):
    fmu = Driver(files[fmi], fmi)
    fmu.fmu.setDebugLogging(False, [])  # every category off
    fmu.initialize(mode=1)
    assert fmu.messages == []  # the schedule's event is not logged
    with pytest.raises(FMICallException):
        fmu.set("q", [np.inf] * 7)
    assert [cat for _, cat, _ in fmu.messages] == ["logStatusError"]
    assert "q[1] = inf refused" in fmu.messages[0][2]
    fmu.free()
