"""Sweeps (vic.sweeps): the same table in-process, on a LocalCluster and on a real Dask
scheduler and worker; a row equals `vic-run run` on its point's scenario; finished runs are
skipped; a worker killed mid-run costs nothing; signals keep the finished rows; bad files
name the key."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from click.testing import CliRunner
from processes import wait_until_gone

from vic.cli.main import main
from vic.logs.reader import read
from vic.sweeps import heap, spec
from vic.sweeps.point import KILL_ONCE
from vic.sweeps.run import sweep

SMALL = """
name = "small"
base = "one_obstacle"
metrics = ["tracking_max_pos", "saturated_steps"]
pass = ["clearance.ball >= 0.008"]  # a summary metric a rule names is measured too

[set]
duration = 1.2

[signals.peak_force]
signal = "|force|"
stat = "max"
from = 0.4
to = 1.0

[signals.mean_tau_null]
signal = "tau_null[3]"
stat = "mean"

[[axes]]
key = "obstacles[0].position[1]"
values = [0.0, 0.04]

[[axes]]
key = "controller.k_avoid"
linspace = [1.0, 5.0, 2]
"""
VARYING = ("wall_time_s", "loop_time_s", "worker")


@pytest.fixture
def small(tmp_path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


def _table(folder: Path) -> list[dict]:
    return pq.read_table(folder / "results.parquet").to_pylist()


def _same(a: list[dict], b: list[dict]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert {k: v for k, v in x.items() if k not in VARYING} == \
            {k: v for k, v in y.items() if k not in VARYING}


def test_points_follow_the_axes(small):
    loaded = spec.load(small)
    assert [p.values for p in loaded.points] == [
        {"obstacles[0].position[1]": 0.0, "controller.k_avoid": 1.0},
        {"obstacles[0].position[1]": 0.0, "controller.k_avoid": 5.0},
        {"obstacles[0].position[1]": 0.04, "controller.k_avoid": 1.0},
        {"obstacles[0].position[1]": 0.04, "controller.k_avoid": 5.0}]
    scenario = loaded.points[3].scenario
    assert scenario.obstacles[0].centre(0.0)[1] == 0.04
    assert scenario.parameters["k_avoid"] == 5.0 and scenario.duration == 1.2
    assert len({p.id for p in loaded.points}) == 4


def test_set_merges_tables_and_replaces_the_rest(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('base = "one_obstacle"\n[set]\ncontroller.k_avoid = 3.0\n'
                    '"obstacles[0].radius" = 0.04\nscene = { mouth = [0.5, 0.0, 0.5] }\n'
                    '[[axes]]\nkey = "duration"\nvalues = [1.0]\n')
    scenario = spec.load(path).points[0].scenario
    assert scenario.parameters["k_avoid"] == 3.0 and scenario.mode == 2  # the rest kept
    assert scenario.demonstrations is not None and scenario.obstacles[0].radius == 0.04
    assert scenario.mouth.tolist() == [0.5, 0.0, 0.5]


def test_zip_random_and_linked_keys(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("""base = "one_obstacle"
combine = "random"
samples = 5
seed = 3
[[axes]]
key = "obstacles[0].position[2]"
values = [0.30, 0.36]
[axes.with]
"obstacles[0].position[0]" = [0.51, 0.52]
[[axes]]
key = "controller.k_avoid"
uniform = [1.0, 9.0]
""")
    first, again = spec.load(path), spec.load(path)
    assert [p.values for p in first.points] == [p.values for p in again.points]
    for p in first.points:
        z, x = p.values["obstacles[0].position[2]"], p.values["obstacles[0].position[0]"]
        assert (z, x) in ((0.30, 0.51), (0.36, 0.52))
        assert 1.0 <= p.values["controller.k_avoid"] <= 9.0
        assert p.scenario.obstacles[0].centre(0.0)[[0, 2]].tolist() == [x, z]
    path.write_text('base = "give_water"\ncombine = "zip"\n[[axes]]\nkey = "duration"\n'
                    'values = [1.0, 2.0]\n[[axes]]\nkey = "step"\nvalues = [0.001, 0.002]\n')
    assert [(p.scenario.duration, p.scenario.step) for p in spec.load(path).points] == \
        [(1.0, 0.001), (2.0, 0.002)]


def test_local_cluster_gives_the_in_process_table(small, tmp_path):
    here = sweep(spec.load(small), tmp_path / "here", in_process=True, progress=False)
    again = sweep(spec.load(small), tmp_path / "again", in_process=True, progress=False)
    assert again.executed == 4
    cluster = sweep(spec.load(small), tmp_path / "cluster", workers=2, progress=False)
    assert here.executed == cluster.executed == 4
    _same(_table(tmp_path / "here"), _table(tmp_path / "again"))  # bit-identical metrics
    _same(_table(tmp_path / "here"), _table(tmp_path / "cluster"))
    rows = _table(tmp_path / "cluster")
    assert len({r["worker"] for r in rows}) <= 2
    assert all(r["worker"].startswith("tcp://127.0.0.1:") for r in rows)
    assert [r["passed"] for r in rows] == [r["clearance.ball"] >= 0.008 for r in rows]
    assert all(r["error"] == "" and r["wall_time_s"] > r["loop_time_s"] > 0 for r in rows)
    # the CSV holds the same numbers, exactly
    lines = (tmp_path / "cluster" / "results.csv").read_text().splitlines()
    header = lines[0].split(",")
    first = dict(zip(header, lines[1].split(",")))
    assert float(first["clearance.ball"]) == rows[0]["clearance.ball"]
    html = (tmp_path / "cluster" / "index.html").read_text()
    for name in ("results.csv", "clearance.ball.png", "peak_force.png"):
        assert name in html and (tmp_path / "cluster" / name).exists()


def test_a_row_equals_vic_run_on_its_point(small, tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["sweep", str(small), "-o", str(tmp_path / "out"),
                                  "--in-process", "--keep-logs"])
    assert result.exit_code == 0, result.output
    assert "4 runs executed" in result.output and "4 of 4 runs in the table" in result.output
    row = _table(tmp_path / "out")[2]
    point = tmp_path / "point.toml"
    assert runner.invoke(main, ["sweep", str(small), "--point", "2", "-o",
                                str(point)]).exit_code == 0
    log = tmp_path / "point.mcap"
    result = runner.invoke(main, ["run", str(point), "-o", str(log)])
    assert result.exit_code == 0, result.output
    run = read(log)
    summary = run.metadata["summary"]
    assert row["clearance.ball"] == summary["min_clearance"]["ball"]
    assert row["tracking_max_pos"] == summary["tracking_max_pos"]
    assert row["saturated_steps"] == summary["saturated_steps"]
    # the signal statistics, from the log that vic-run run wrote
    t = run.times["/controller"]
    force = np.linalg.norm(run.controller["force"], axis=1)
    window = (t >= 0.4 - 1e-9) & (t <= 1.0 + 1e-9)
    assert row["peak_force"] == pytest.approx(force[window].max(), rel=1e-12)
    assert row["mean_tau_null"] == pytest.approx(np.mean(run.controller["tau_null"][:, 3]),
                                                 rel=1e-9)
    # the kept log is the same run
    kept = read(tmp_path / "out" / row["log"])
    np.testing.assert_array_equal(kept.q, run.q)


def test_a_sweep_run_again_skips_finished_runs(small, tmp_path):
    out = tmp_path / "out"
    assert sweep(spec.load(small), out, in_process=True, progress=False).executed == 4
    again = sweep(spec.load(small), out, in_process=True, progress=False)
    assert (again.executed, again.skipped, len(again.rows)) == (0, 4, 4)
    small.write_text(SMALL.replace("values = [0.0, 0.04]", "values = [0.0, 0.04, 0.08]"))
    more = sweep(spec.load(small), out, in_process=True, progress=False)
    assert (more.executed, more.skipped, len(more.rows)) == (2, 4, 6)
    # a line cut short by a kill while it was written is a run to do again, not an error
    with open(out / "runs.jsonl", "a") as f:
        f.write('{"id": "cut')
    assert sweep(spec.load(small), out, in_process=True, progress=False).executed == 0


def test_a_killed_worker_is_retried_and_its_row_appears_once(small, tmp_path, monkeypatch):
    marker = tmp_path / "killed"
    monkeypatch.setenv(KILL_ONCE, str(marker))  # the workers inherit it
    outcome = sweep(spec.load(small), tmp_path / "out", workers=2, progress=False)
    assert marker.exists()  # a worker did die mid-run
    assert outcome.executed == 4
    rows = _table(tmp_path / "out")
    assert sorted(r["point"] for r in rows) == [0, 1, 2, 3]
    assert all(r["error"] == "" for r in rows)
    lines = (tmp_path / "out" / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 4


def test_a_run_that_fails_is_a_row_with_its_error(small, tmp_path, monkeypatch):
    from vic.cosim import runner

    real = runner.simulate

    def simulate(setup, sink, **kwargs):  # the runs with k_avoid = 5 fail, in two ways
        if setup.scenario.parameters["k_avoid"] == 5.0:
            if setup.scenario.obstacles[0].centre(0.0)[1] == 0.0:
                raise RuntimeError("the plant went away")
            return runner.Outcome("error: the FMU refused", 0.0)
        return real(setup, sink, **kwargs)
    monkeypatch.setattr(runner, "simulate", simulate)
    result = _cli(["sweep", str(small), "-o", str(tmp_path / "out"), "--in-process"])
    assert result.exit_code == 1
    assert "2 of 4 runs failed with an error" in result.output
    rows = _table(tmp_path / "out")
    assert [r["error"] for r in rows] == ["", "RuntimeError: the plant went away", "",
                                          "error: the FMU refused"]
    assert [r["passed"] for r in rows][1::2] == [False, False]
    assert math.isnan(rows[1]["clearance.ball"]) and rows[0]["clearance.ball"] > 0


def _cli(args):
    return CliRunner().invoke(main, args)


@pytest.mark.parametrize("body, message", [
    ('[[axes]]\nkey = "obstacles[0].colour"\nvalues = [1]\n',
     "axes[0], line 2: obstacles[0].colour = 1: the scenario cannot be run: "
     "obstacles[0].colour: unknown key"),
    ('[[axes]]\nkey = "obstacles[3].radius"\nvalues = [0.1]\n',
     "axes[0].key, line 3: index 3 is out of range: the base has 1"),
    ('[[axes]]\nkey = "controller.k_avoid"\nvalues = []\n',
     "axes[0].values, line 4: expected a list of at least one value"),
    ('[[axes]]\nkey = "controller.k_avoid"\nvalues = ["strong"]\n',
     "axes[0], line 2: controller.k_avoid = 'strong': the scenario cannot be run: "
     "controller.k_avoid: expected a number"),
    ('metrics = ["clearance.wall"]\n[[axes]]\nkey = "duration"\nvalues = [1.0]\n',
     "metrics, line 2: point 0 (duration = 1): clearance.wall: the scenario has no obstacle"),
    ('metrics = ["tracking_median"]\n[[axes]]\nkey = "duration"\nvalues = [1.0]\n',
     "metrics, line 2: unknown metric 'tracking_median'"),
    ('[signals.x]\nsignal = "|speed|"\n[[axes]]\nkey = "duration"\nvalues = [1.0]\n',
     "signals.x.signal, line 3: unknown signal 'speed'"),
    ('[signals.x]\nsignal = "force"\n[[axes]]\nkey = "duration"\nvalues = [1.0]\n',
     "signals.x.signal, line 3: force has 3 components"),
    ('pass = ["tracking_max_pos > big"]\n[[axes]]\nkey = "duration"\nvalues = [1.0]\n',
     "pass, line 2: 'tracking_max_pos > big': expected a finite number, got 'big'"),
    ('combine = "zip"\n[[axes]]\nkey = "duration"\nvalues = [1.0]\n[[axes]]\nkey = "step"\n'
     'values = [0.001, 0.002]\n', "axes, line 3: combine = 'zip' needs axes of one length"),
])
def test_bad_sweep_files_name_the_key(tmp_path, body, message):
    path = tmp_path / "bad.toml"
    path.write_text('base = "one_obstacle"\n' + body)
    result = _cli(["sweep", str(path), "-o", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert f"Error: {path}: {message}" in result.output
    assert not (tmp_path / "out").exists()  # refused before anything ran


def test_an_unreachable_scheduler_is_bad_input(small, tmp_path, monkeypatch):
    from vic.sweeps import engine

    monkeypatch.setattr(engine, "CONNECT_TIMEOUT", "1s")
    result = _cli(["sweep", str(small), "-o", str(tmp_path / "out"), "--scheduler",
                   "tcp://127.0.0.1:9"])
    assert result.exit_code == 2, result.output
    assert "Error: --scheduler tcp://127.0.0.1:9: cannot reach the Dask scheduler" in result.output
    assert not (tmp_path / "out" / "results.csv").exists()  # no empty tables


def test_point_out_of_range_and_unknown_sweep(small, tmp_path):
    result = _cli(["sweep", str(small), "--point", "4", "-o", str(tmp_path / "p.toml")])
    assert result.exit_code == 2 and "the sweep has 4 points (0 to 3)" in result.output
    result = _cli(["sweep", "no_such_sweep", "-o", str(tmp_path / "out")])
    assert result.exit_code == 2 and "not a shipped sweep" in result.output


def test_shipped_sweeps_load():
    from vic import resources

    shipped = resources.shipped_sweeps()
    assert {"obstacle_offset", "push_phase"} <= set(shipped)
    offsets = spec.load("obstacle_offset")
    lateral = {p.values["obstacles[0].position[1]"] for p in offsets.points}
    assert 0.0 in lateral and min(lateral) == -0.06 and max(lateral) == 0.06
    assert len(spec.load("push_phase").points) > 1


@pytest.mark.parametrize("signum, where", [
    (signal.SIGTERM, ["--workers", "2"]), (signal.SIGINT, ["--workers", "2"]),
    (signal.SIGKILL, ["--workers", "2"]), (signal.SIGTERM, ["--in-process"])])
def test_a_signal_stops_the_sweep_and_keeps_finished_rows(tmp_path, signum, where):
    path = tmp_path / "long.toml"
    path.write_text('base = "one_obstacle"\nmetrics = ["clearance.ball"]\n[set]\n'
                    'duration = 4.0\n[[axes]]\nkey = "obstacles[0].position[1]"\n'
                    'linspace = [-0.06, 0.06, 13]\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "vic", "sweep", str(path), "-o", str(out),
                             *where], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while not (out / "runs.jsonl").exists() or not (out / "runs.jsonl").read_text():
        assert proc.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    # SIGINT as Ctrl-C sends it: to the whole group, workers included
    os.killpg(proc.pid, signum) if signum == signal.SIGINT else proc.send_signal(signum)
    _, err = proc.communicate(timeout=60)
    lines = (out / "runs.jsonl").read_text().splitlines()
    finished = len(lines)
    assert 1 <= finished < 13
    assert all(json.loads(line)["error"] == "" for line in lines)  # no run stored half-done
    if signum == signal.SIGKILL:  # no handler ran: the rows are in runs.jsonl
        assert proc.returncode == -signum
    else:
        assert proc.returncode == 128 + signum, err
        assert "Traceback" not in err
        assert len(_table(out)) == finished
        assert f"its tables hold the {finished} runs that finished" in err
    assert not wait_until_gone(proc.pid)  # no worker left behind
    # and the sweep goes on from there
    again = subprocess.run([sys.executable, "-m", "vic", "sweep", str(path), "-o", str(out),
                            "--in-process"], capture_output=True, text=True)
    assert again.returncode == 0, again.stderr
    assert f"{13 - finished} runs executed, {finished} found finished" in again.stdout


def test_a_real_scheduler_and_worker(small, tmp_path, monkeypatch):
    """`dask scheduler` and `dask worker` as separate processes on 127.0.0.1."""
    from distributed import Client

    bin_dir = Path(sys.executable).parent
    address_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([bin_dir / "dask", "scheduler", "--host", "127.0.0.1",
                               "--port", "0", "--no-dashboard", "--scheduler-file",
                               address_file], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        deadline = time.monotonic() + 60
        while not address_file.exists() or not address_file.read_text():
            assert time.monotonic() < deadline and procs[0].poll() is None
            time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen([bin_dir / "dask", "worker", address, "--nthreads", "1",
                                       "--nworkers", "1", "--no-dashboard", "--host",
                                       "127.0.0.1"], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True))
        result = subprocess.run([bin_dir / "vic-run", "sweep", str(small), "-o",
                                 str(tmp_path / "out"), "--scheduler", address],
                                capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, result.stderr
        here = sweep(spec.load(small), tmp_path / "here", in_process=True, progress=False)
        assert here.executed == 4
        _same(_table(tmp_path / "here"), _table(tmp_path / "out"))
        assert all(r["worker"].startswith("tcp://127.0.0.1:") for r in _table(tmp_path / "out"))
        with Client(address) as dask:  # the sweep's end resumed the worker's profiler
            assert list(dask.run(_profiling).values()) == [[True, True]]
        result = subprocess.run([bin_dir / "vic-run", "sweep", str(small), "-o",
                                 str(tmp_path / "by-env")], capture_output=True, text=True,
                                timeout=300, env={**os.environ, "DASK_SCHEDULER_ADDRESS": address})
        assert result.returncode == 0, result.stderr
        _same(_table(tmp_path / "here"), _table(tmp_path / "by-env"))
        # a worker with another vic than the client's is refused before anything runs
        import vic
        from vic.errors import RunError
        from vic.sweeps import engine

        monkeypatch.setattr(vic, "__version__", "0.0.0+other")
        with pytest.raises(RunError, match=r"has vic \S+, this is vic 0.0.0\+other"):
            with engine.client(address, None):
                pass
    finally:
        for proc in reversed(procs):
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


# a worker's profiler on or off (a lambda, so that Dask sends it by value: a worker started
# apart cannot import this module)
_profiling = lambda dask_worker: [dask_worker.periodic_callbacks[name].is_running()  # noqa: E731
                                  for name in ("profile", "profile-cycle")]


def test_the_workers_profiler_pauses_while_a_sweep_is_registered():
    from vic.sweeps import engine
    from vic.sweeps.plugin import PauseProfiler

    with engine.client(None, 1) as dask:
        assert list(dask.run(_profiling).values()) == [[True, True]]
        dask.register_plugin(PauseProfiler())
        assert list(dask.run(_profiling).values()) == [[False, False]]
        dask.unregister_worker_plugin(PauseProfiler.name)
        assert list(dask.run(_profiling).values()) == [[True, True]]


# the page faults of a second PyBullet world made after one was closed, and the process's
# resident memory (MiB, in pages of 4 KiB); lambdas, sent by value like _profiling
_world_faults = lambda: __import__("vic.sweeps.heap").sweeps.heap.world_faults()  # noqa: E731
_resident = lambda: int(open("/proc/self/statm").read().split()[1]) * 4096 >> 20  # noqa: E731

NANNY = {"MALLOC_TRIM_THRESHOLD_": "65536"}  # what distributed's nanny gives its workers


@pytest.mark.skipif(not heap.available(), reason="glibc's mallopt only")
def test_a_run_reuses_the_memory_the_run_before_freed():
    """Under a Dask nanny's malloc setting each PyBullet world was faulted in anew; kept, the
    next reuses the last one's pages; restored, the kept memory goes back to the kernel."""
    script = ("from vic.sweeps import heap\n"
              "resident = lambda: int(open('/proc/self/statm').read().split()[1]) * 4096 >> 20\n"
              "free = heap.world_faults()\n"
              "heap.keep()\nkept = heap.world_faults()\nholding = resident()\n"
              "heap.restore()\nprint(free, kept, holding - resident())\n")
    out = subprocess.run([sys.executable, "-c", script], env={**os.environ, **NANNY},
                         capture_output=True, text=True, check=True).stdout
    free, kept, handed_back = map(int, out.split()[-3:])
    assert free > 3000  # ~7300 pages: 28 MB
    assert kept < 300
    assert handed_back > 10  # MiB


@pytest.mark.skipif(not heap.available(), reason="glibc's mallopt only")
def test_a_sweeps_workers_keep_the_memory_while_it_is_registered():
    from vic.sweeps import engine
    from vic.sweeps.plugin import KeepHeap

    def on_worker(f):
        return list(dask.run(f).values())[0]
    with engine.client(None, 1) as dask:
        assert on_worker(_world_faults) > 3000  # the nanny's setting
        dask.register_plugin(KeepHeap())
        assert on_worker(_world_faults) < 300
        holding = on_worker(_resident)
        dask.unregister_worker_plugin(KeepHeap.name)
        assert holding - on_worker(_resident) > 10  # MiB handed back


@pytest.mark.parametrize("beside", [False, True])
def test_the_row_sink_adds_chunks_in_order_and_raises_what_adding_raised(beside):
    """A plant-FMU run's chunks are added by a helper thread while the loop fills the other
    buffer (RowSink beside): the same chunks, in order, none overwritten before it is added."""
    import threading

    from vic.sweeps.point import CHUNK, RowSink

    seen = []

    def add(start, rows):
        time.sleep(0.01)  # slower than the loop: a buffer reused too early would show
        seen.append((start, rows.copy(), threading.get_ident()))
    sink = RowSink(3, add, beside=beside)
    total = 3 * CHUNK + 123
    for k in range(total):
        sink.rows()[0] = k
        sink.commit()
    sink.close()
    assert [start for start, _, _ in seen] == [0, CHUNK, 2 * CHUNK, 3 * CHUNK]
    np.testing.assert_array_equal(np.concatenate([rows[:, 0] for _, rows, _ in seen]),
                                  np.arange(total))
    assert all((thread != threading.get_ident()) == beside for _, _, thread in seen)

    def fail(start, rows):
        raise ValueError(f"chunk at {start}")
    sink = RowSink(3, fail, beside=beside)
    with pytest.raises(ValueError, match="chunk at 0"):
        for _ in range(CHUNK + 1):
            sink.rows()[0] = 0.0
            sink.commit()
        sink.close()
