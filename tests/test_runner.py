"""Co-simulation runs of the shipped scenarios, their MCAP logs read back, and their claims."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from vic.errors import RunError
from vic.learning.schedule import load as load_schedule
from vic.logs import topics as T
from vic.logs.reader import payloads, read
from vic.scenario import load
from vic.workflows.run import run

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ["give_water", "give_water_latent", "one_obstacle", "two_obstacles",
             "moving_obstacle", "push"]


def _short(name, tmp_path, duration=2.0):
    scenario = load(ROOT / "scenarios" / f"{name}.toml")
    return dataclasses.replace(scenario, duration=duration, output=tmp_path / f"{name}.mcap")


@pytest.mark.parametrize("name", SCENARIOS)
def test_short_run_logs_every_topic_at_its_rate(name, tmp_path):
    duration = 2.5 if name == "push" else 2.0  # the first push starts at 2 s
    scenario = _short(name, tmp_path, duration)
    summary = run(scenario)
    assert summary.stop_reason == "completed"
    log = read(scenario.output)
    n = int(round(duration / scenario.step))
    for topic in T.EVERY_STEP:
        assert log.counts[topic] == n, topic
        assert np.allclose(np.diff(log.times[topic]), scenario.step)
    assert log.counts[T.STIFFNESS] == n // T.STIFFNESS_EVERY
    assert log.counts[T.TF] == n // T.TF_EVERY
    # /tf is posed by the logged joint states of the same step: its tool frame is the TCP
    # the FMU computed from them
    assert np.allclose(log.frames["wam_tool"][:, :3], log.ee_pos[::T.TF_EVERY], atol=1e-9)
    assert log.counts[T.ROBOT_DESCRIPTION] == 1 and "<robot" in log.urdf
    if scenario.obstacles:
        assert log.counts[T.OBSTACLES] == n // T.OBSTACLES_EVERY
    else:
        assert T.OBSTACLES not in log.counts
    if name == "push":
        assert [p["active"] for p in log.pushes] == [True, False]
        assert log.times[T.PUSHES] == pytest.approx([2.0, 2.3])
    assert log.metadata["scenario"] == scenario.text
    assert log.metadata["stop_reason"] == "completed"
    assert len(log.metadata["fmu_sha256"]) == 64
    assert log.q.shape == (n, 7) and np.all(np.isfinite(log.q))
    # the logged torque is what the FMU asked for, within the limits
    assert np.all(np.abs(log.tau) <= np.array([82.1, 109.5, 65.2, 31.2, 12.4, 12.4, 2.2]))


def test_two_runs_give_identical_payloads(tmp_path):
    from vic.logs.recorder import CHUNK, RING

    # longer than the writer's ring, whose slots are reused from then on
    first = _short("one_obstacle", tmp_path / "a", 1.2 * RING * CHUNK * 1e-3)
    second = dataclasses.replace(first, output=tmp_path / "b" / "one_obstacle.mcap")
    run(first)
    run(second)
    a, b = payloads(first.output), payloads(second.output)
    assert len(a) > 4000 and a == b


def test_fmi2_run_matches_fmi3(tmp_path):
    scenario = _short("give_water_latent", tmp_path, 0.5)
    run(scenario, fmi=3, output=tmp_path / "three.mcap")
    run(scenario, fmi=2, output=tmp_path / "two.mcap")
    assert read(tmp_path / "three.mcap").q.tobytes() == read(tmp_path / "two.mcap").q.tobytes()


@pytest.mark.parametrize("exc, reason", [(KeyboardInterrupt, "interrupted"),
                                         (RunError, "error: stop here")])
def test_an_interrupted_run_leaves_a_finished_log(tmp_path, exc, reason):
    scenario = _short("give_water", tmp_path, 3.0)

    def progress(steps):
        if steps > 1200:
            raise exc("stop here")
    summary = run(scenario, progress=progress)
    assert summary.stop_reason == reason
    log = read(scenario.output)
    assert log.metadata["stop_reason"] == reason
    assert log.counts[T.JOINT_STATES] == summary.steps == 1500  # progress after 3 blocks


def test_one_obstacle_full_length(tmp_path):
    """Fig. 6 with the paper's law: clearance kept, the deviation in the null space of Omega,
    back on the reference."""
    scenario = dataclasses.replace(load(ROOT / "scenarios" / "one_obstacle.toml").papers_law(),
                                   output=tmp_path / "one_obstacle.mcap")
    summary = run(scenario)
    log = read(scenario.output)
    ball = scenario.obstacles[0]
    distance = np.linalg.norm(log.ee_pos - ball.centre(0.0), axis=1)
    assert distance.min() > ball.radius  # never inside the safety sphere
    assert summary.min_clearance["ball"] == pytest.approx(distance.min() - ball.radius)

    schedule = load_schedule(scenario.output.with_suffix(".vics"))
    projector = schedule.omega @ schedule.omega_pinv
    near = log.controller["lambda"][:, 0] > 0
    assert near.any()
    deviation = np.zeros((len(log.t), 6))
    deviation[:, :3] = log.ee_pos - log.ref_pos
    in_task = np.linalg.norm(deviation[near] @ projector.T, axis=1)
    total = np.linalg.norm(deviation[near], axis=1)
    share = np.sum(in_task**2) / np.sum(total**2)
    assert share < 0.1  # over 90 % of the deviation's energy is in the null space of Omega

    # each passage ends when lambda falls back to 0; one second later, within 1 cm again
    edges = np.flatnonzero(near[:-1] & ~near[1:])
    assert len(edges) >= 1
    error = np.linalg.norm(log.ee_pos - log.ref_pos, axis=1)
    for end in edges:
        later = end + int(1.0 / scenario.step)
        following = np.flatnonzero(near[later:])
        stop = later + (following[0] if following.size else len(near) - later)
        assert error[later:stop].max() < 0.01
    print(f"one_obstacle: min clearance {1e3 * summary.min_clearance['ball']:.1f} mm, task share "
          f"{100 * share:.1f} %, error 1 s after passing "
          f"{[round(float(1e3 * error[e + 1000]), 2) for e in edges]} mm")


def test_the_foxglove_layout_is_fresh_and_names_logged_topics():
    import json

    from vic.logs import layout

    committed = (ROOT / layout.FILE).read_text()
    assert committed == layout.text(), "run vic-run layout"
    text = json.dumps(json.loads(committed))
    for topic in (T.ROBOT_DESCRIPTION, T.EE_POSE, T.EE_REFERENCE, T.OBSTACLES, T.STIFFNESS,
                  T.STIFFNESS_ELLIPSOID, T.REFERENCE_PATH, T.TRAIL, T.CONTROLLER):
        assert topic in text


def test_another_robots_layout_follows_its_base_frame(tmp_path):
    import json

    from click.testing import CliRunner

    from vic.cli.main import main

    out = tmp_path / "panda.json"
    result = CliRunner().invoke(main, ["layout", "--robot", "panda", "-o", str(out)])
    assert result.exit_code == 0, result.output
    text = out.read_text()
    assert '"followTf": "panda_link0"' in text and "wam_base" not in text
    assert json.loads(text) and "Franka Emika Panda, reference, obstacles" in text
    refused = CliRunner().invoke(main, ["layout", "--robot", "panda"])
    assert refused.exit_code == 2 and "give -o" in refused.output


def test_the_tcp_trail_is_the_logged_tcp_path_after_the_ring_wraps(tmp_path):
    """/ee/trail's points are the logged TCP positions of every TRAIL_STEP-th step (the trail
    once kept views of the writer's ring, which later chunks overwrote after 4 s)."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from vic.logs.recorder import CHUNK, RING

    scenario = _short("give_water", tmp_path, 1.5 * RING * CHUNK * 1e-3)
    run(scenario)
    log = read(scenario.output)
    with open(scenario.output, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        trails = [(m.log_time, [(p.x, p.y, p.z) for p in d.entities[0].lines[0].points])
                  for _, _, m, d in reader.iter_decoded_messages(topics=[T.TRAIL])]
    assert len(trails) == round(scenario.duration / scenario.step) // T.TRAIL_EVERY - 1
    for ns, points in trails:
        step = ns // round(scenario.step * 1e9)
        steps = np.arange(step, -1, -T.TRAIL_STEP)[:T.TRAIL_POINTS][::-1]
        assert np.array_equal(np.array(points), log.ee_pos[steps]), ns


def test_the_scripts_flag_changes_are_the_same_block_by_block(tmp_path):
    """A pause and an obstacle that appears and disappears: the steps whose Boolean inputs
    change, found block by block as the runner asks for them, are the whole run's."""
    from vic.cosim.script import Script

    path = tmp_path / "s.toml"
    path.write_text('duration = 2.0\n[controller]\nmode = 0\n'
                    '[[pauses]]\nstart = 0.5\nduration = 0.25\n'
                    '[[obstacles]]\nname = "ball"\nradius = 0.05\nposition = [0.5, 0.0, 0.5]\n'
                    'appear = 0.3\ndisappear = 1.2\n')
    script = Script(load(path))
    _, active, paused = script.steps(0, 2000)
    flags = np.column_stack([paused, active])
    by_hand = np.r_[True, np.any(flags[1:] != flags[:-1], axis=1)]
    assert np.flatnonzero(by_hand).tolist() == [0, 300, 500, 750, 1200]
    blocks = [script.steps_and_changes(k, min(k + 300, 2000)) for k in range(0, 2000, 300)]
    np.testing.assert_array_equal(np.concatenate([b[3] for b in blocks]), by_hand)
    np.testing.assert_array_equal(np.concatenate([b[1] for b in blocks]), active)
    np.testing.assert_array_equal(np.concatenate([b[2] for b in blocks]), paused)
