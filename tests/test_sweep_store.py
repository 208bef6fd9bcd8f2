"""A sweep's folder (issue 20, classes 3 and 4): a cut or undecodable line of runs.jsonl is
set aside and its run runs again, the file stays one JSON object a line; a second sweep into
a folder in use is refused naming the process, a dead process's lock is taken over."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

EXE = Path(sys.executable).with_name("vic-run")
SWEEP = """base = "one_obstacle"
metrics = ["tracking_max_pos"]
[set]
duration = 0.2
[[axes]]
key = "controller.k_avoid"
values = [1.0, 2.0, 3.0]
"""


def vic_run(*args):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True,
                          timeout=300)


@pytest.fixture
def done(tmp_path) -> tuple[Path, Path, list[bytes]]:
    """A finished 3-point sweep: its file, its folder and the lines of runs.jsonl."""
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    out = tmp_path / "out"
    result = vic_run("sweep", path, "--in-process", "-o", out)
    assert result.returncode == 0, result.stderr
    lines = (out / "runs.jsonl").read_bytes().splitlines()
    assert len(lines) == 3
    return path, out, lines


def _rows(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]


@pytest.mark.parametrize("damage", ["cut", "not utf-8", "not an object", "no newline"])
def test_a_damaged_line_is_set_aside_and_its_run_runs_again(done, damage):
    path, out, lines = done
    last = lines[-1]
    broken = {"cut": last[: len(last) // 2], "not utf-8": b"\xff\xfe" + last,
              "not an object": b"[1, 2, 3]", "no newline": last}[damage]
    ending = b"" if damage in ("cut", "no newline") else b"\n"
    (out / "runs.jsonl").write_bytes(b"\n".join(lines[:-1]) + b"\n" + broken + ending)
    result = vic_run("sweep", path, "--in-process", "-o", out)
    assert result.returncode == 0, result.stderr
    rows = _rows(out)  # every line one JSON object again
    assert sorted(r["id"] for r in rows) == sorted(json.loads(x)["id"] for x in lines)
    assert len(pq.read_table(out / "results.parquet")) == 3
    rejected = sorted(out.glob("runs.rejected-*.jsonl"))
    if damage == "no newline":  # a whole row: kept, and the next one starts on its own line
        assert rejected == [] and "Warning" not in result.stderr
        assert "0 runs executed, 3 found finished" in result.stdout
    else:
        assert [p.name for p in rejected] == ["runs.rejected-1.jsonl"]
        assert rejected[0].read_bytes() == broken + b"\n"  # kept as it was
        warning = [line for line in result.stderr.splitlines() if line.startswith("Warning")]
        assert len(warning) == 1 and "1 lines were no run's row" in warning[0]
        assert "runs.rejected-1.jsonl" in warning[0]
        assert "1 runs executed, 2 found finished" in result.stdout


def test_a_second_sweep_into_a_folder_in_use_is_refused(done):
    path, out, lines = done
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path\n"
         "from vic.sweeps.engine import lock\n"
         "with lock(Path(sys.argv[1])):\n    print('held', flush=True); time.sleep(60)",
         str(out)], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    before = (out / "runs.jsonl").read_bytes()
    result = vic_run("sweep", path, "--in-process", "-o", out)
    assert result.returncode == 2, result.stderr
    assert f"another sweep is writing into this folder (process {holder.pid}" in result.stderr
    assert (out / "runs.jsonl").read_bytes() == before
    holder.send_signal(signal.SIGKILL)  # dead: its lock file stays, its lock does not
    holder.communicate()
    assert (out / ".lock").exists()
    result = vic_run("sweep", path, "--in-process", "-o", out)
    assert result.returncode == 0, result.stderr
    assert (out / ".lock").read_text().strip() != str(holder.pid)


def test_two_sweeps_at_once_write_each_run_once(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(SWEEP)
    out = tmp_path / "out"
    both = [subprocess.Popen([str(EXE), "sweep", str(path), "--in-process", "-o", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for _ in range(2)]
    results = [(p.communicate(timeout=300)[1], p.returncode) for p in both]
    codes = sorted(code for _, code in results)
    assert codes in ([0, 0], [0, 2]), results  # the second waited its turn or was refused
    rows = _rows(out)
    assert len(rows) == 3 and len({r["id"] for r in rows}) == 3
    assert os.path.exists(out / "results.parquet")
