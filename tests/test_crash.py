"""Crash-safe runs and logs: real signals to a running vic-run, a write that fails, and logs
cut short and recovered."""

import io
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import zstandard
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from processes import wait_until_gone

from vic.logs import topics as T
from vic.logs.reader import read
from vic.logs.writer_process import RUNNER_DIED

ROOT = Path(__file__).resolve().parents[1]
VIC_RUN = str(Path(sys.executable).with_name("vic-run"))


def _long_scenario(tmp_path: Path, seconds: float = 60.0) -> Path:
    text = (ROOT / "scenarios" / "give_water.toml").read_text()
    text = re.sub(r"^duration = .*$", f"duration = {seconds}", text, flags=re.M)
    text = text.replace('"demos/give_water"', f'"{ROOT / "scenarios" / "demos" / "give_water"}"')
    path = tmp_path / "long.toml"
    path.write_text(text)
    return path


def _start(tmp_path, log):
    """vic-run in a session (and process group) of its own, once its log has begun."""
    process = subprocess.Popen([VIC_RUN, "run", str(_long_scenario(tmp_path)), "-o", str(log)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 120
    while not (log.exists() and log.stat().st_size > 300_000):  # chunks are on disk
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the run did not start"
        time.sleep(0.05)
    return process


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143),
                                       (signal.SIGHUP, 129), (signal.SIGKILL, -9)])
def test_a_signal_mid_run_leaves_a_finished_log_and_no_process(sig, code, tmp_path):
    log = tmp_path / "run.mcap"
    process = _start(tmp_path, log)
    os.kill(process.pid, sig)  # the runner alone, as `timeout` and Dask's nanny do
    out, err = process.communicate(timeout=60)  # the writer holds none of our pipes
    assert process.returncode == code, err
    assert wait_until_gone(process.pid) == []  # the writer too, also after SIGKILL
    info = subprocess.run([VIC_RUN, "info", str(log)], capture_output=True, text=True)
    assert info.returncode == 0, info.stderr  # opens without recovery
    run = read(log)
    steps = int(run.metadata["complete_steps"])
    assert run.counts[T.JOINT_STATES] == steps >= 500  # at least a chunk, of a 60 s run
    np.testing.assert_allclose(run.t, np.arange(steps) * 1e-3)  # every step, in order
    if sig == signal.SIGKILL:
        assert run.metadata["stop_reason"] == RUNNER_DIED
        assert steps % 500 == 0  # the chunks handed over; at most the last partial one lost
    else:
        name = signal.Signals(sig).name
        assert run.metadata["stop_reason"] == f"interrupted by {name}"
        assert err.strip().splitlines()[-1] == (
            f"Error: {log}: interrupted by {name}; the log holds the {steps} steps that ran "
            f"({steps * 1e-3:.3f} s)")
        assert "Traceback" not in err


def _limit_file_size():
    resource.setrlimit(resource.RLIMIT_FSIZE, (2_500_000, 2_500_000))


def test_a_failed_write_stops_the_run_with_one_line_and_leaves_a_recoverable_file(tmp_path):
    log = tmp_path / "run.mcap"
    process = subprocess.Popen([VIC_RUN, "run", str(_long_scenario(tmp_path)), "-o", str(log)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=_limit_file_size, start_new_session=True)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 1
    assert wait_until_gone(process.pid) == []
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.strip()]
    assert "Traceback" not in err and len(lines) == len(set(lines))
    errors = [line for line in lines if line.startswith("Error:")]
    assert len(errors) == 1, lines
    held = re.fullmatch(rf"Error: {re.escape(str(log))}: writing the log failed: file too "
                        r"large; the file holds (\d+\.\d+) s of the run \((\d+) steps\): "
                        rf"`vic-run recover {re.escape(str(log))} -o FIXED.mcap` finishes it",
                        errors[0])
    assert held, errors[0]
    assert float(held.group(1)) == pytest.approx(int(held.group(2)) * 1e-3)
    info = subprocess.run([VIC_RUN, "info", str(log)], capture_output=True, text=True)
    assert info.returncode == 2 and "vic-run recover" in info.stderr  # unfinished, said so
    fixed = tmp_path / "fixed.mcap"
    done = subprocess.run([VIC_RUN, "recover", str(log), "-o", str(fixed)], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    run = read(fixed)
    assert run.counts[T.JOINT_STATES] == int(held.group(2)) > 1000
    assert run.metadata["recovered"] == "true"
    assert run.metadata["scenario_path"] == str(tmp_path / "long.toml")


def _messages_in_whole_chunks(path: Path, cut: int) -> int:
    """Independently of vic.logs.recover: the messages of the chunks that end before `cut`,
    from the finished file's chunk index."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
        total = 0
        for index in summary.chunk_indexes:
            if index.chunk_start_offset + index.chunk_length > cut:
                continue
            f.seek(index.chunk_start_offset)
            chunk = next(iter(StreamReader(io.BytesIO(f.read(index.chunk_length)),
                                           skip_magic=True, emit_chunks=True).records))
            data = zstandard.ZstdDecompressor().decompress(
                chunk.data, max_output_size=chunk.uncompressed_size)
            total += sum(isinstance(r, Message) for r in _records(data))
    return total


def _records(data: bytes):
    """The records of a chunk's contents (a stream without magic or footer)."""
    try:
        yield from StreamReader(io.BytesIO(data), skip_magic=True).records
    except EndOfFile:
        return


def test_recover_keeps_every_message_of_every_whole_chunk_at_ten_random_cuts(tmp_path):
    source = ROOT / "tests" / "baselines" / "push.mcap"
    data = source.read_bytes()
    rng = np.random.default_rng(12)
    for cut in sorted(rng.integers(16, len(data) - 1, 10)):
        broken = tmp_path / f"cut{cut}.mcap"
        broken.write_bytes(data[:cut])
        assert subprocess.run([VIC_RUN, "info", str(broken)], capture_output=True).returncode == 2
        fixed = tmp_path / f"fixed{cut}.mcap"
        done = subprocess.run([VIC_RUN, "recover", str(broken), "-o", str(fixed)],
                              capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        info = subprocess.run([VIC_RUN, "info", str(fixed)], capture_output=True, text=True)
        assert info.returncode == 0, info.stderr
        run = read(fixed)
        assert sum(run.counts.values()) == _messages_in_whole_chunks(source, cut), cut
        assert run.metadata["recovered"] == "true"
