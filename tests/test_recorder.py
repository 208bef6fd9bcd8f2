"""The log recorder: its shared-memory ring, and a writer that is slow, fails or dies."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from vic.cosim.row import layout
from vic.logs import recorder as R, topics as T, writer_process as W
from vic.logs.reader import read
from vic.model import cached, robot as description


def _recorder(path, on_chunk=None, **tally):
    links, link_frames = cached.link_frames()
    return R.Recorder(path, {
        "urdf": description.URDF_PATH.read_text(), "joint_names": list(description.JOINT_NAMES),
        "base_link": description.BASE_LINK, "step_ns": 1_000_000, "step": 1e-3, "mode": 1,
        "links": links, "link_frames": link_frames, "ellipsoid_scale": 1e-4,
        "obstacles": [], "script": None, "pushes": []}, {"step": "0.001"}, on_chunk=on_chunk,
        **tally)


def _fill(recorder, steps):
    for k in range(steps):
        row = recorder.row()
        row[:] = 0.0
        row[layout()["q"]] = k * 1e-4  # q: each step's own value
        row[layout()["ee_quat"].start] = 1.0
        recorder.commit()


def test_a_slow_writer_holds_the_loop_back_but_loses_nothing(tmp_path, monkeypatch):
    encode = W.encode

    def slow(*args, **options):  # a writer far slower than the loop: the ring fills, the loop waits
        time.sleep(0.05)
        encode(*args, **options)
    monkeypatch.setattr(W, "encode", slow)
    steps = (R.RING + 3) * R.CHUNK + 123  # round the ring more than once, and a partial chunk
    seen = []
    recorder = _recorder(tmp_path / "slow.mcap", lambda start, rows: seen.append((start, rows[:, 0].copy())))
    _fill(recorder, steps)
    recorder.close({"stop_reason": "completed"})
    assert [start for start, _ in seen] == list(range(0, steps, R.CHUNK))
    assert np.array_equal(np.concatenate([q for _, q in seen]), np.arange(steps) * 1e-4)
    log = read(tmp_path / "slow.mcap")
    assert log.counts[T.JOINT_STATES] == steps
    assert np.array_equal(log.q[:, 0], np.arange(steps) * 1e-4)  # every step once, in order
    assert np.allclose(log.t, np.arange(steps) * 1e-3, rtol=0, atol=1e-12)


def test_an_encoding_error_is_raised_at_close_and_the_file_is_finished(tmp_path, monkeypatch):
    encode = W.encode

    def failing(writer, init, start, rows, push_state, **options):
        if start >= R.CHUNK:
            raise ValueError("cannot encode this")
        encode(writer, init, start, rows, push_state, **options)
    monkeypatch.setattr(W, "encode", failing)
    recorder = _recorder(tmp_path / "bad.mcap")
    with pytest.raises(R.LogWriteError, match="cannot encode this"):
        _fill(recorder, R.RING * R.CHUNK * 2)  # the loop hears of it within a ring of steps
    assert recorder._start <= (R.RING + 2) * R.CHUNK
    with pytest.raises(R.LogWriteError, match="bad.mcap: encoding step 500 and on failed: "
                       "ValueError.*cannot encode this"):
        recorder.close({"stop_reason": "completed"})
    log = read(tmp_path / "bad.mcap")  # what was encoded before the error, and the metadata
    assert log.counts[T.JOINT_STATES] == R.CHUNK
    assert log.metadata["stop_reason"] == "completed"
    assert log.metadata["complete_steps"] == str(R.CHUNK)


def test_a_dead_writer_ends_the_run_with_a_message(tmp_path):
    recorder = _recorder(tmp_path / "dead.mcap")
    os.kill(recorder._process.pid, signal.SIGKILL)
    recorder._process.join()
    with pytest.raises(R.LogWriteError, match="dead.mcap: the log writer died"):
        _fill(recorder, 10 * R.CHUNK)
    with pytest.raises(R.LogWriteError, match="dead.mcap: the log writer died"):
        recorder.close({})


def test_the_writer_tallies_the_summary_the_runner_would(tmp_path):
    """With PyBullet the writer process adds every chunk to the summary's tally (off the
    loop): its summary, returned and in the log's metadata, is the one a tally of the same
    rows in this process gives."""
    import dataclasses
    from dataclasses import asdict

    from vic.cosim import runner
    from vic.cosim.script import Script
    from vic.scenario import load
    from vic.workflows.run import record

    scenario = dataclasses.replace(load("one_obstacle"), duration=1.2)
    setup = runner.prepare(scenario, 3, tmp_path / "run.mcap")
    here = setup.tally(Script(scenario))
    summary = record(setup, tmp_path / "run.mcap", on_chunk=here.add)
    expected = asdict(here.summary(tmp_path / "run.mcap", "completed", summary.wall_time))
    assert summary.steps == 1200 and summary.min_arm_clearance  # it measured the whole arm
    assert asdict(summary) == expected
    assert read(tmp_path / "run.mcap").metadata["summary"] == expected


def test_a_failing_tally_is_reported_and_leaves_no_summary(tmp_path, monkeypatch):
    from vic.cosim.summary import Tally

    class Failing(Tally):
        def __init__(self):
            pass

        def add(self, start, rows):
            raise ValueError("cannot tally this")
    recorder = _recorder(tmp_path / "tally.mcap", tally=Failing(), tally_in_writer=True)
    with pytest.raises(R.LogWriteError, match="cannot tally this"):
        _fill(recorder, 3 * R.CHUNK)
        recorder.close({"stop_reason": "completed"})
    log = read(tmp_path / "tally.mcap")
    assert "summary" not in log.metadata
    assert log.counts[T.JOINT_STATES] == R.CHUNK  # the file keeps what was written


def test_a_recorder_never_closed_lets_the_interpreter_exit(tmp_path):
    """A caller that drops its recorder unclosed (here: exits with it open) neither hangs nor
    loses what it handed over: the writer finishes the file with every full chunk."""
    path = tmp_path / "unclosed.mcap"
    script = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
              "from test_recorder import _recorder, _fill\n"
              f"_fill(_recorder({str(path)!r}), {2 * R.CHUNK + 200})\n")
    done = subprocess.run([sys.executable, "-c", script], timeout=60)
    assert done.returncode == 0
    log = read(path)
    assert log.counts[T.JOINT_STATES] == 2 * R.CHUNK  # the partial chunk was never handed over
    assert log.metadata["stop_reason"] == W.RUNNER_DIED
