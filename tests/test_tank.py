"""The energy tank (passivity = 1) on push_entering_drinking, through FMPy and PyBullet: the
power of the variable stiffness recomputed from the log alone, against the tank's account."""

import dataclasses

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vic.cosim.summary import orientation_error
from vic.learning.schedule import load as load_schedule
from vic.logs.reader import read
from vic.model.quaternion import pose_error, pose_error_rate, quat_multiply
from vic.scenario import load
from vic.workflows.run import run

# a tank small enough that the push empties it (its valve acts) and that storing stops
SMALL = {"passivity": 1, "tank_initial": 0.02, "tank_min": 0.01, "tank_max": 0.03,
         "tank_valve": 0.01}


def test_the_pose_error_rate_is_the_derivative_of_the_pose_error(model):
    """pose_error_rate (through H(Q), Eq. 30) against central differences of pose_error."""
    rng = np.random.default_rng(4)
    for _ in range(10):
        q, dq = rng.uniform(-1, 1, 7), rng.normal(0, 0.5, 7)
        ref_pos, ref_twist = rng.normal(0, 0.3, 3), rng.normal(0, 0.5, 6)
        ref_quat = Rotation.random(random_state=rng).as_quat(scalar_first=True)

        def error(t):
            pos, quat = model.tcp_pose(q + t * dq)
            turn = Rotation.from_rotvec(ref_twist[3:] * t).as_quat(scalar_first=True)
            ref = quat_multiply(ca.DM(turn), ca.DM(ref_quat))  # omega_d in the base frame
            return np.array(pose_error(pos, quat, ref_pos + t * ref_twist[:3], ref)).ravel()

        h = 1e-6
        numeric = (error(h) - error(-h)) / (2 * h)
        twist = np.array(model.jacobian(q)).dot(dq)
        rate = pose_error_rate(model.tcp_pose(q)[1], ca.DM(ref_quat), ca.DM(twist),
                               ca.DM(ref_twist))
        np.testing.assert_allclose(np.array(rate).ravel(), numeric, atol=1e-7)


def _run(tmp_path, name, parameters, mode=1):
    scenario = load("push_entering_drinking")
    out = tmp_path / f"{name}.mcap"
    run(dataclasses.replace(scenario, output=out, mode=mode,
                            parameters={**scenario.parameters, **parameters}))
    return read(out), load_schedule(out.with_suffix(".vics"))


def _variable_power(log, schedule, mode=1):
    """(n,) W: -(K_var e)^T de/dt from the log alone (K_P of /stiffness interpolated to the
    control steps, K_min the smallest eigenvalue of each block over the schedule's samples,
    e from the logged pose and reference, de/dt by central differences); in mode 2 the
    variable wrench is P K_var P e."""
    t = log.times["/ee/pose"]
    kmin = [min(np.linalg.eigvalsh(k[b, b]).min() for k in schedule.kp)
            for b in (slice(0, 3), slice(3, 6))]
    error = np.hstack([log.ref_pos - log.ee_pos, orientation_error(log.ee_quat, log.ref_quat)])
    rate = np.gradient(error, t, axis=0)
    k_var = np.zeros((len(t), 6, 6))
    for block, key, k0 in ((slice(0, 3), "position", kmin[0]),
                           (slice(3, 6), "orientation", kmin[1])):
        samples = np.asarray(log.stiffness[key]).reshape(-1, 3, 3) - k0 * np.eye(3)
        k_var[:, block, block] = np.stack([np.interp(t, log.stiffness["time"], samples[:, i, j])
                                           for i in range(3) for j in range(3)],
                                          axis=1).reshape(-1, 3, 3)
    if mode == 2:
        projector = schedule.omega @ schedule.omega_pinv
        k_var = projector @ k_var @ projector
    return -np.einsum("nij,nj,ni->n", k_var, error, rate)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tank")
    return {"off": _run(tmp, "off", {}), "small": _run(tmp, "small", SMALL),
            "latent": _run(tmp, "latent", SMALL, mode=2)}


def test_without_the_tank_the_varying_stiffness_injects_energy(runs):
    log, schedule = runs["off"]
    power = _variable_power(log, schedule)
    injected = np.sum(power) * 1e-3
    assert 0.05 < injected < 0.1  # 0.073 J
    logged = np.asarray(log.controller["port_power"])
    assert np.sum(logged) * 1e-3 == pytest.approx(injected, rel=0.03)
    assert np.corrcoef(power, logged)[0, 1] > 0.99


@pytest.mark.parametrize("run_name, mode", [("small", 1), ("latent", 2)])
def test_with_the_tank_the_variable_part_spends_only_what_the_tank_holds(runs, run_name, mode):
    log, schedule = runs[run_name]
    tank = np.asarray(log.controller["tank_energy"])
    logged = np.asarray(log.controller["port_power"])
    power, dt = _variable_power(log, schedule, mode), 1e-3
    assert np.corrcoef(power, logged)[0, 1] > 0.99
    assert tank.min() >= SMALL["tank_min"]
    assert tank.max() <= SMALL["tank_max"] + 1e-4
    # over every window [a, b]: energy put in <= tank(a) + what the tank took in over the
    # window (tank(b) - tank(a) + what it paid out)
    given = np.concatenate([[0], np.cumsum(power * dt)])[:-1]
    paid = np.concatenate([[0], np.cumsum(np.maximum(logged, 0) * dt)])[:-1]
    # for each b: max over a <= b of (given(b) - given(a)) - (tank(b) + paid(b) - paid(a))
    lowest = np.minimum.accumulate(given - paid)
    assert np.max((given - paid) - lowest - tank) <= 2e-4
    assert tank.min() < SMALL["tank_min"] + SMALL["tank_valve"]  # the valve acted
    if mode == 1:  # less energy went in than without the tank, and the motion changed
        assert np.sum(power) * dt < 0.9 * np.sum(_variable_power(*runs["off"])) * dt
        assert np.max(np.abs(log.ee_pos - runs["off"][0].ee_pos)) > 1e-4


def test_the_default_tank_is_never_empty_on_the_shipped_push(tmp_path):
    """With the default tank (0.5 J to start) the valve stays open on this push: the run
    equals the one without the tank, and the tank ends fuller than it started."""
    log, _ = _run(tmp_path, "default", {"passivity": 1})
    tank = np.asarray(log.controller["tank_energy"])
    off, _ = _run(tmp_path, "off", {})
    assert np.array_equal(log.q, off.q)
    assert tank[-1] > tank[0] == 0.5
