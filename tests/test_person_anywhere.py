"""The person anywhere (issue targets, on the shipped scenarios): the ProMP conditioned on the
mouth brings the glass there, as stiff as at the demonstrated mouth, in mode 2; the head moving
while drinking is followed online. Each summary figure is checked against a replay of the log."""

import dataclasses

import numpy as np
import pytest

from vic.cosim.script import Script
from vic.cosim.summary import DRINKING
from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run

CENTRE = np.array([0.50, 0.0, 0.40])  # of the box the shipped anywhere set's mouths are in
TORQUE_RATE_LIMIT = 5000.0  # N m/s, the FMU's torque_rate_limit default


def _run(tmp_path, name, **changes):
    scenario = dataclasses.replace(load(name), output=tmp_path / f"{name}.mcap", **changes)
    return scenario, run(scenario), read(tmp_path / f"{name}.mcap")


def _drinking_replay(scenario, summary, log):
    """The summary's drinking figures, recomputed from the log: distance of the logged TCP
    from the scripted mouth over the steps whose logged phase is in DRINKING of the
    reference, and K_P's smallest eigenvalue over the logged stiffness (100 Hz)."""
    phase = log.controller["phase"]
    lo, hi = (f * summary.phase_end for f in DRINKING)  # the reference ran to its end
    mask = (phase >= lo) & (phase <= hi)
    mouth = Script(scenario).mouth(0, len(log.t))
    mouth = np.broadcast_to(scenario.mouth, log.ee_pos.shape) if mouth is None else mouth
    off = np.linalg.norm(log.ee_pos - mouth, axis=1)[mask]
    at = np.searchsorted(log.controller["time"], log.stiffness["time"])
    k_mask = mask[np.minimum(at, len(mask) - 1)]
    k = np.linalg.eigvalsh(log.stiffness["position"][k_mask].reshape(-1, 3, 3))[:, 0]
    return off.mean(), off.max(), k.mean()


@pytest.fixture(scope="module")
def centre(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("centre"), "give_water_elsewhere", mouth=CENTRE)


# Two corners of the +-10 cm box: its 20 demonstrations' mouths (drawn uniformly) reach to
# up to 15 mm short of them per axis, which the summary says (mouth_outside)
@pytest.mark.parametrize("mouth, outside", [((0.50, -0.08, 0.40), 0.0), ((0.60, 0.10, 0.50), 0.02),
                                            ((0.40, -0.10, 0.30), 0.02)],
                         ids=["give_water_elsewhere", "far_left_high", "near_right_low"])
def test_the_glass_is_held_at_the_mouth_wherever_it_is(tmp_path, centre, mouth, outside):
    scenario, summary, log = _run(tmp_path, "give_water_elsewhere", mouth=np.array(mouth))
    assert summary.stop_reason == "completed" and summary.saturated_steps == 0
    assert summary.mouth_outside <= outside
    assert summary.drinking_error_mean < 0.005 and summary.drinking_error_max < 0.010
    assert summary.drinking_stiffness >= 0.8 * centre[1].drinking_stiffness
    replay = _drinking_replay(scenario, summary, log)
    assert np.allclose(replay[:2], [summary.drinking_error_mean, summary.drinking_error_max],
                       rtol=1e-6)
    assert replay[2] == pytest.approx(summary.drinking_stiffness, rel=0.01)


def test_unconditioned_the_glass_misses_the_mouth(tmp_path, centre):
    """[controller] condition = false: the reference is the demonstrations' mean, which
    drinks near the box's centre, 8 cm from give_water_elsewhere's mouth."""
    _, summary, _ = _run(tmp_path, "give_water_elsewhere", condition=False)
    assert summary.drinking_error_mean > 0.06
    assert centre[1].drinking_error_mean < 0.002  # the centre: where the mean drinks


def test_the_head_moves_while_drinking_and_the_glass_follows(tmp_path):
    """head_moves: the head goes 4 cm sideways from 4.6 to 5.4 s; the FMU re-conditions on
    its mouth inputs: within 8 mm of the mouth 1 s after the head stops, no torque-rate
    limit reached (nor a torque step near it in the log)."""
    scenario, summary, log = _run(tmp_path, "head_moves")
    mouth = Script(scenario).mouth(0, len(log.t))
    assert np.allclose(mouth[np.searchsorted(log.t, 6.0)], [0.50, -0.04, 0.40])
    off = np.linalg.norm(log.ee_pos - mouth, axis=1)
    assert off[np.searchsorted(log.t, 6.4)] < 0.008
    assert summary.saturated_steps == 0
    rate = np.abs(np.diff(log.tau, axis=0)).max() / scenario.step
    assert rate < 0.5 * TORQUE_RATE_LIMIT
    assert summary.drinking_error_mean < 0.005 and summary.drinking_error_max < 0.010
    replay = _drinking_replay(scenario, summary, log)
    assert np.allclose(replay[:2], [summary.drinking_error_mean, summary.drinking_error_max],
                       rtol=1e-6)
