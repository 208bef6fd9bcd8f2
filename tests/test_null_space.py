"""The dynamically consistent null-space projector (null_space = 1): through FMPy against
PyBullet's mass matrix and Jacobian, by hand for the latent law, and on one_obstacle."""

import dataclasses

import numpy as np
import pybullet
import pytest
from fmu_driver import Driver

from vic.controller import contract
from vic.controller.export import export
from vic.controller.law import PROJECTOR_GUARD, laws
from vic.cosim.summary import orientation_error
from vic.demos.give_water import demonstrations
from vic.learning.fit import fit_schedule
from vic.learning.schedule import load as load_schedule
from vic.learning.schedule import save
from vic.logs.reader import read
from vic.model.robots import WAM
from vic.scenario import load
from vic.workflows.run import run

NO_LIMITS = {"torque_limit": [1e6] * 7, "torque_rate_limit": 1e9}


@pytest.fixture(scope="module")
def fmu_file(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("null_space")
    return export(save(fit_schedule(demonstrations(20, seed=0)), tmp / "a.vics"), tmp / "c.fmu", 3)


def _bullet_dynamics(bullet, q):
    """PyBullet's M(q) (7, 7) and J(q) (6, 7) at the TCP."""
    client, robot, tool = bullet
    for j, qj in enumerate(q):
        pybullet.resetJointState(robot, j, float(qj), 0.0, physicsClientId=client)
    mass = np.array(pybullet.calculateMassMatrix(robot, list(map(float, q)),
                                                 physicsClientId=client))
    lin, ang = pybullet.calculateJacobian(robot, tool, [0.0] * 3, list(map(float, q)), [0.0] * 7,
                                          [0.0] * 7, physicsClientId=client)
    return mass, np.vstack([lin, ang])


def _guard_inactive(mass, jac):
    """The law's guard, by hand: the L D L^T pivots of A = J M^-1 J^T over A's diagonal."""
    a = jac @ np.linalg.solve(mass, jac.T)
    low = np.linalg.cholesky(a)
    return np.min(np.diag(low) ** 2 / np.diag(a)) > PROJECTOR_GUARD


def _share(jac, mass, tau):
    return np.linalg.norm(jac @ np.linalg.solve(mass, tau)) / np.linalg.norm(tau)


def test_dynamic_null_space_torques_do_not_accelerate_the_task(fmu_file, bullet, random_configs,
                                                               model):
    """|J M^-1 tau_null| / |tau_null| <= 1e-9 with the URDF's M (the kinematic projector's is
    over 1e-3), and tau_null = (I - J^T Lambda J M^-1) tau_0 with M and J from PyBullet and
    tau_0 of Eq. (10). With PyBullet's M the share is at most 1e-3 of the kinematic one's
    (1e-9 to 2e-7): Bullet diagonalises each link's inertia tensor, so its M differs from the
    URDF's by up to 5e-10 of its largest entry (test_model_vs_pybullet), and J M^-1 J^T's
    condition number (about 1e5) scales that up."""
    rng = np.random.default_rng(5)
    kinematic = Driver(fmu_file, 3).initialize(mode=1, **NO_LIMITS)
    dynamic = Driver(fmu_file, 3).initialize(mode=1, null_space=1, **NO_LIMITS)
    checked, kinematic_share = 0, []
    for q in random_configs[:60]:
        mass, jac = _bullet_dynamics(bullet, q)
        if not _guard_inactive(mass, jac):
            continue
        dq = rng.normal(0, 0.5, 7)
        for fmu in (kinematic, dynamic):
            fmu.set("q", q)
            fmu.set("dq", dq)
        tau_null = dynamic.get("tau_null")
        assert _share(jac, np.array(model.mass_matrix(q)), tau_null) <= 1e-9
        k_null = kinematic.get("tau_null")
        assert _share(jac, mass, tau_null) <= 1e-3 * _share(jac, mass, k_null)
        mu = np.exp(-4 * q[5] ** 2)
        # self_motion_damping, self_motion_decay (with PyBullet's M at ready) and
        # wrist_damping at their defaults
        tau0 = -0.05 * dq - 10.0 * np.diag(_bullet_dynamics(bullet, WAM.ready)[0]) * dq
        tau0[[4, 6]] -= 0.02 * mu * 2 * dq[[4, 6]]
        lam = np.linalg.inv(jac @ np.linalg.solve(mass, jac.T))
        by_hand = tau0 - jac.T @ lam @ jac @ np.linalg.solve(mass, tau0)
        np.testing.assert_allclose(tau_null, by_hand, rtol=1e-6, atol=1e-9 * np.abs(tau0).max())
        kinematic_share.append(_share(jac, mass, k_null))
        checked += 1
    assert checked >= 50  # the guard stays off over most of the joint space
    assert np.median(kinematic_share) > 1e-3


def test_the_latent_null_force_makes_no_task_acceleration(bullet, random_configs, model):
    """Mode 2: the null-space force after the dynamic projection, f', gives P A f' = 0 with
    A = J M^-1 J^T (to 1e-9 with the URDF's M; with PyBullet's, at most 1e-3 of what the
    kinematic projection's (I - P) f gives)."""
    projected = {n: laws(model, null_space=n)[2] for n in (0, 1)}
    omega = np.linalg.qr(np.random.default_rng(2).normal(size=(6, 3)))[0]
    projector = omega @ omega.T
    field = {name: k for k, (name, *_) in enumerate(contract.OBSTACLE_FIELDS)}
    for q in random_configs[60:80]:
        mass, jac = _bullet_dynamics(bullet, q)
        if not _guard_inactive(mass, jac):
            continue
        pos = np.array(model.tcp_pose(q)[0]).ravel()
        obstacles = np.zeros((len(contract.OBSTACLE_FIELDS), contract.N_OBSTACLES))
        obstacles[[field["x"], field["y"], field["z"]], 0] = pos + [0.03, 0.02, 0.0]
        obstacles[field["radius"], 0] = 0.02
        obstacles[field["active"], 0] = 1
        force = {}
        for n, law in projected.items():
            out = law(q=q, dq=np.zeros(7), ref_pos=pos + 0.01, ref_quat=[1, 0, 0, 0],
                      ref_vel=np.zeros(6), kp=np.zeros((6, 6)), kd=np.zeros((6, 6)),
                      projector=projector, obstacles=obstacles,
                      params=[100, 600, 0.5, 35, 0.03, 5, 0.05, 0.02, 0.05, 0, 10], kmin=[0, 0],
                      valve=1, escape_last=np.zeros((3, contract.N_OBSTACLES)))
            force[n] = np.array(out["wrench"]).ravel()  # K_P = K_D = 0: the null-space part
        assert np.linalg.norm(force[1]) > 1.0
        a = jac @ np.linalg.solve(np.array(model.mass_matrix(q)), jac.T)
        assert np.linalg.norm(projector @ a @ force[1]) <= 1e-9 * np.linalg.norm(a @ force[1])
        a = jac @ np.linalg.solve(mass, jac.T)
        assert (np.linalg.norm(projector @ a @ force[1])
                <= 1e-3 * np.linalg.norm(projector @ a @ force[0]))


def test_the_guard_keeps_torques_finite_at_a_singular_configuration(model):
    """q = 0 (the arm straight up) makes J M^-1 J^T singular; the guarded inverse stays finite."""
    for mode, law in laws(model, null_space=1).items():
        out = law(q=np.zeros(7), dq=np.full(7, 0.3), ref_pos=np.zeros(3), ref_quat=[1, 0, 0, 0],
                  ref_vel=np.zeros(6), kp=np.zeros((6, 6)), kd=np.zeros((6, 6)),
                  projector=np.diag([1.0, 0, 1, 0, 0, 0]),
                  obstacles=np.zeros((len(contract.OBSTACLE_FIELDS), contract.N_OBSTACLES)),
                  params=[100, 600, 0.5, 35, 0.03, 5, 0.05, 0.02, 0.05, 1, 0], kmin=[0, 0], valve=1,
                  escape_last=np.zeros((3, contract.N_OBSTACLES)))
        tau_null = np.array(out["tau_null"]).ravel()
        assert np.all(np.isfinite(np.array(out["tau"]))), mode
        assert np.linalg.norm(tau_null) <= np.linalg.norm(0.05 * np.full(7, 0.3)) * 10


def _task_share(log, schedule):
    """sum |P e|^2 / sum |e|^2 over the run: the share of the pose error in the task."""
    run = read(log)
    error = np.hstack([run.ref_pos - run.ee_pos, orientation_error(run.ee_quat, run.ref_quat)])
    projected = error @ (schedule.omega @ schedule.omega_pinv).T
    return np.sum(projected ** 2) / np.sum(error ** 2)


def test_on_one_obstacle_the_dynamic_projector_disturbs_the_task_less(tmp_path, model):
    scenario = load("one_obstacle").papers_law()  # the paper's law: its projector compared
    shares = {}
    for null_space in (0, 1):
        out = tmp_path / f"n{null_space}.mcap"
        run(dataclasses.replace(scenario, output=out,
                                parameters={**scenario.parameters, "null_space": null_space}))
        shares[null_space] = _task_share(out, load_schedule(out.with_suffix(".vics")))
    assert shares[1] < shares[0]
    # the guard never acts along the task (docs/fmu.md): the projector is exact there
    for q in read(out).q[::100]:
        assert _guard_inactive(np.array(model.mass_matrix(q)), np.array(model.jacobian(q)))


@pytest.mark.parametrize("null_space", [0, 1])
def test_the_few_obstacle_law_gives_the_full_laws_numbers(null_space, model, random_configs):
    """While no obstacle beyond the first FEW_OBSTACLES slots is active, the FMU steps
    vic_law2[_dynamic]_few: the same outputs, bit for bit, as the law of every slot, whatever
    the inactive slots hold (their escape directions are the law's own zeros)."""
    full = laws(model, null_space=null_space)[2]
    few = laws(model, null_space=null_space, few=True)[2]
    assert few.name().endswith("_few") and few.n_instructions() < 0.9 * full.n_instructions()
    rng = np.random.default_rng(null_space)
    omega = np.linalg.qr(rng.normal(size=(6, 3)))[0]
    for q in random_configs[:30]:
        pos = np.array(model.tcp_pose(q)[0]).ravel()
        obstacles = np.zeros((len(contract.OBSTACLE_FIELDS), contract.N_OBSTACLES))
        obstacles[:3] = pos[:, None] + rng.normal(size=(3, contract.N_OBSTACLES)) * 0.05
        obstacles[3] = rng.uniform(0.01, 0.06, contract.N_OBSTACLES)
        obstacles[4, :contract.FEW_OBSTACLES] = rng.integers(0, 2, contract.FEW_OBSTACLES)
        escape = rng.normal(size=(3, contract.N_OBSTACLES))
        escape[:, contract.FEW_OBSTACLES:] = 0.0
        args = dict(q=q, dq=rng.normal(size=7) * 0.3, ref_pos=pos + 0.01, ref_quat=[1, 0, 0, 0],
                    ref_vel=rng.normal(size=6) * 0.1, kp=np.diag(rng.uniform(100, 900, 6)),
                    kd=np.diag(rng.uniform(5, 40, 6)), projector=omega @ omega.T,
                    obstacles=obstacles, kmin=[50, 5], valve=rng.uniform(0.5, 1),
                    params=[100, 600, 0.5, 35, 0.03, 50, 0.05, 0.02, 0.05, 1, 10],
                    escape_last=escape, arm_activation=rng.uniform(0, 1))
        a, b = full(**args), few(**args)
        assert np.all(np.isfinite(np.array(a["tau"])))
        for name in contract.LAW_OUTPUTS:
            assert np.array_equal(np.array(a[name]), np.array(b[name])), name


def test_a_run_on_the_few_obstacle_law_is_the_full_laws(tmp_path):
    """one_obstacle with the paper's law steps vic_law2_few; with a third obstacle active far
    away (a ghost) it steps the law of every slot: the same joint angles and torques, bit
    for bit, while the ball on the path acts."""
    base = load("one_obstacle").papers_law()
    far = dataclasses.replace(base.obstacles[0], name="far", solid=False, appear=0.0,
                              disappear=float("inf"), waypoints=np.array([[0.0, 3.0, 3.0, 3.0]]))
    runs = []
    for k, scenario in enumerate((base, dataclasses.replace(
            base, obstacles=(*base.obstacles, dataclasses.replace(far, name="far1"), far)))):
        run(dataclasses.replace(scenario, duration=6.0, output=tmp_path / f"{k}.mcap"))
        runs.append(read(tmp_path / f"{k}.mcap"))
    few, full = runs
    assert few.controller["lambda"][:, 0].max() > 0.5  # the ball acted
    assert np.array_equal(few.q, full.q) and np.array_equal(few.tau, full.tau)
