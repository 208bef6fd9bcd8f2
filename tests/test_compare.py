"""Tube comparison of logged runs: verdicts, tolerances, exit codes, reports."""

import copy
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from vic.compare.tube import CompareError, Tolerances, compare, load_tolerances
from vic.logs import topics as T
from vic.logs.reader import read
from vic.workflows.run import run

ROOT = Path(__file__).resolve().parents[1]
BASELINES = ROOT / "tests" / "baselines"


@pytest.fixture(scope="module")
def base():
    return read(BASELINES / "one_obstacle.mcap")


def _vic_run(*args):
    exe = Path(sys.executable).with_name("vic-run")
    return subprocess.run([str(exe), *args], capture_output=True, text=True)


def test_identical_traces_pass(base):
    result = compare(base, copy.deepcopy(base))
    assert result.passed and len(result.verdicts) > 150
    assert all(v.max_error == 0 for v in result.verdicts)


def test_an_offset_beyond_the_tube_fails_naming_signal_and_time(base):
    cand = copy.deepcopy(base)
    k = np.searchsorted(cand.t, 0.8)
    cand.q[k:k + 50, 3] += 0.01  # rad, outside abs 1e-6 + rel 1e-3 |q| (|q| < 3.1)
    result = compare(base, cand)
    assert not result.passed
    assert [v.signal for v in result.failures] == ["/joint_states.position[3]"]
    failure = result.failures[0]
    assert 0.8 <= failure.violation_time < 0.85
    assert failure.max_error == pytest.approx(0.01, rel=1e-6)


def test_a_shift_in_time_within_the_time_tolerance_passes(base):
    cand = copy.deepcopy(base)
    cand.times = {topic: t + 0.001 for topic, t in cand.times.items()}  # 1 ms later
    assert compare(base, cand, _tolerances(time=0.0)).failures  # without one it fails
    result = compare(base, cand, _tolerances(time=0.002))
    assert result.passed, [v.signal for v in result.failures][:5]


def _tolerances(**kw):
    tol = Tolerances()
    return dataclasses.replace(tol, default=dataclasses.replace(tol.default, **kw))


def test_near_zero_signals_do_not_fail(base):
    cand = copy.deepcopy(base)
    lam = cand.controller["lambda"].astype(float)
    lam[:, 5] = 1e-9 * np.sin(np.arange(len(lam)))  # an unused slot: baseline exactly 0
    cand.controller["lambda"] = lam
    assert np.all(base.controller["lambda"][:, 5] == 0)
    assert compare(base, cand).passed


def test_different_lengths_are_reported(base):
    cand = copy.deepcopy(base)
    cut = len(cand.t) // 2
    for topic in list(cand.times):
        keep = cand.times[topic] <= cand.t[cut]
        cand.times[topic] = cand.times[topic][keep]
    cand.q, cand.dq, cand.tau = cand.q[:cut + 1], cand.dq[:cut + 1], cand.tau[:cut + 1]
    for name in ("ee_pos", "ee_quat", "ref_pos", "ref_quat"):
        setattr(cand, name, getattr(cand, name)[:cut + 1])
    for fields, topic in ((cand.controller, T.CONTROLLER), (cand.stiffness, T.STIFFNESS)):
        for key in fields:
            fields[key] = fields[key][:len(cand.times[topic])]
    cand.frames = {k: v[:len(cand.times[T.TF])] for k, v in cand.frames.items()}
    cand.obstacles = cand.obstacles[:len(cand.times[T.OBSTACLES])]
    result = compare(base, cand)
    assert not result.passed and result.length_mismatch
    assert "different lengths" in result.notes[0] and "compared over the common span" in result.notes[0]
    assert all(v.passed for v in result.verdicts)  # the common part is the same


def test_tolerance_file_overrides_by_pattern(tmp_path, base):
    path = tmp_path / "tol.toml"
    path.write_text('[default]\nabs = 1e-6\n[[signals]]\nmatch = "/joint_states.position*"\n'
                    'abs = 0.01\n')
    tols = load_tolerances(path)
    assert tols.of("/joint_states.position[3]").abs == 0.01
    assert tols.of("/joint_states.velocity[3]").abs == 1e-6
    cand = copy.deepcopy(base)
    cand.q[:, 3] += 1e-3
    assert compare(base, cand, tols).passed
    path.write_text("[default]\nabs = -1\n")
    with pytest.raises(CompareError, match="default.abs: expected a finite number >= 0"):
        load_tolerances(path)


def test_signal_selection(base):
    cand = copy.deepcopy(base)
    cand.q[:, 3] += 1e-3
    result = compare(base, cand, patterns=["/ee/*"])
    assert result.passed and all(v.signal.startswith("/ee/") for v in result.verdicts)
    with pytest.raises(CompareError, match="no signal matches /nothing"):
        compare(base, cand, patterns=["/nothing"])


def test_exit_codes_and_reports(tmp_path):
    same = _vic_run("compare", str(BASELINES / "push.mcap"), str(BASELINES / "push.mcap"))
    assert same.returncode == 0 and "signals pass" in same.stdout
    # a missing topic on one side (push has no obstacles, one_obstacle does)
    missing = _vic_run("compare", str(BASELINES / "push.mcap"), str(BASELINES / "one_obstacle.mcap"))
    assert missing.returncode == 2 and "topic /arm_clearance is missing in the baseline" in missing.stderr
    assert "Traceback" not in missing.stderr
    nofile = _vic_run("compare", str(tmp_path / "none.mcap"), str(BASELINES / "push.mcap"))
    assert nofile.returncode == 2 and "none.mcap" in nofile.stderr
    text = tmp_path / "text.mcap"
    text.write_text("hello")
    notmcap = _vic_run("compare", str(text), str(BASELINES / "push.mcap"))
    assert notmcap.returncode == 2 and "text.mcap: cannot read the log" in notmcap.stderr
    # a regression, with the reports
    differ = _vic_run("compare", str(BASELINES / "give_water.mcap"),
                      str(BASELINES / "give_water_latent.mcap"), "--report", str(tmp_path / "r"))
    assert differ.returncode == 1 and "REGRESSION" in differ.stdout
    summary = json.loads((tmp_path / "r" / "report.json").read_text())
    assert summary["passed"] is False and summary["failures"] > 0
    page = (tmp_path / "r" / "report.html").read_text()
    assert page.count("data:image/png;base64,") == summary["failures"]


def test_a_changed_controller_gain_makes_compare_exit_1(tmp_path):
    from vic.workflows.baselines import short

    scenario = short("give_water", tmp_path / "gain.mcap")
    params = dict(scenario.parameters, online_stiffness=True, k_pos_max=500.0)
    run(dataclasses.replace(scenario, parameters=params))
    result = _vic_run("compare", str(BASELINES / "give_water.mcap"), str(tmp_path / "gain.mcap"),
                      "--tolerances", str(BASELINES / "tolerances.toml"))
    assert result.returncode == 1
    assert "/stiffness.position" in result.stdout


def test_a_log_with_the_json_controller_reads_and_compares_as_todays(tmp_path):
    """/controller was JSON before 2026-12-17; tests/old_logs/ holds one_obstacle's first
    0.1 s written then. Today's run of it logs /controller as protobuf, and every field reads
    back as the same value (to round-off: the model's expressions were rewritten later that
    day, which moved the torques by up to 9e-14 N m), so older baselines compare as before."""
    from mcap.reader import make_reader

    from vic.scenario import load

    old_path = ROOT / "tests" / "old_logs" / "one_obstacle_json_controller.mcap"
    new_path = tmp_path / "new.mcap"
    run(dataclasses.replace(load("one_obstacle"), duration=0.1, output=new_path))
    encodings = []
    for path in (old_path, new_path):
        with path.open("rb") as f:
            channels = make_reader(f).get_summary().channels.values()
            encodings.append({c.topic: c.message_encoding for c in channels}[T.CONTROLLER])
    assert encodings == ["json", "protobuf"]
    old, new = read(old_path), read(new_path)
    assert list(old.controller) == list(new.controller) and len(new.t) == 100
    for key, values in old.controller.items():
        if values.dtype.kind == "f":
            np.testing.assert_allclose(values, new.controller[key], rtol=1e-9, atol=1e-12,
                                       err_msg=key)
        else:
            np.testing.assert_array_equal(values, new.controller[key], err_msg=key)
    result = compare(old, new)
    assert result.passed and all(v.max_error < 1e-9 for v in result.verdicts)
