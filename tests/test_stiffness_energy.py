"""The energy a varying stiffness puts into its spring (the summary's stiffness_energy), by
hand on made-up rows and through FMPy and PyBullet on push_entering_drinking."""

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from vic.cosim.row import layout
from vic.cosim.script import Script
from vic.cosim.summary import Tally, orientation_error
from vic.model.quaternion import pose_error
from vic.scenario import load
from vic.workflows.run import run


def test_orientation_error_is_the_laws():
    rng = np.random.default_rng(3)
    quats = Rotation.random(20, random_state=rng).as_quat(scalar_first=True)
    refs = Rotation.random(20, random_state=rng).as_quat(scalar_first=True)
    ours = orientation_error(quats, refs)
    for q, r, e in zip(quats, refs, ours):
        law = np.array(pose_error(ca.DM.zeros(3), ca.DM(q), ca.DM.zeros(3), ca.DM(r))).ravel()
        np.testing.assert_allclose(e, law[3:], atol=1e-14)


def test_a_stiffness_step_at_a_constant_error_puts_in_half_e_dk_e(tmp_path):
    scenario = load("give_water")
    row = layout()
    rows = np.zeros((10, row.width))
    rows[:, row["ee_quat"]] = rows[:, row["ref_quat"]] = [1.0, 0.0, 0.0, 0.0]
    rows[:, row["ref_pos"]] = [0.02, 0.0, -0.01]  # e = ref - ee = (0.02, 0, -0.01) m
    k1, k2 = np.diag([200.0, 900.0, 300.0]), np.diag([800.0, 900.0, 500.0])
    rows[:, row["stiffness_pos"]] = k1.ravel()
    rows[6:, row["stiffness_pos"]] = k2.ravel()
    rows[:, row["stiffness_ori"]] = np.eye(3).ravel()
    tally = Tally(scenario, Script(scenario))
    tally.add(0, rows[:4])
    tally.add(4, rows[4:])  # the step falls inside the second chunk
    e = np.array([0.02, 0.0, -0.01])
    assert tally.energy == pytest.approx(0.5 * e @ (k2 - k1) @ e)
    tally.add(10, rows[:1])  # back down to k1 across a chunk boundary: the energy goes back
    assert tally.energy == pytest.approx(0.0, abs=1e-15)


def test_raising_the_stiffness_under_a_push_puts_energy_in(tmp_path):
    """Without a passive stiffness (the energy tank), the varying K_P is an energy source."""
    pushed = run(load("push_entering_drinking"), output=tmp_path / "pushed.mcap")
    quiet = run(load("give_water"), output=tmp_path / "quiet.mcap")
    assert pushed.stop_reason == "completed"
    assert pushed.stiffness_energy > 0.05  # J: 0.073 here
    assert pushed.stiffness_energy > 100 * abs(quiet.stiffness_energy)
