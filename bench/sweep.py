"""Benchmark a sweep: serial in one process against a 2-worker Dask LocalCluster.

    python bench/sweep.py [ROUNDS] [SWEEP]

The sweep: 12 runs of give_water shortened to 10 s (1 kHz, mode 1), one per joint damping.
Each round times, each into a fresh folder: the whole sweep serial (--in-process) and on a
2-worker LocalCluster started for it (what `vic-run sweep` costs, start and close included),
then the runs alone (no planning, tables or figures) serial and on a warm 2-worker cluster
(up already, as a real cluster is: `dask scheduler` and `dask worker` in processes of their
own). The speed-ups are medians of the per-round ratios. Each round also runs the 12 points as today without a
sweep: a `vic-run run` process per point's scenario file, one after another. The per-run overhead is each run's wall time on a warm
worker (its second and later runs) less its co-simulation loop: the task's unpickling, the FMU
load and instantiation, the plant's creation, the summary and the row. SWEEP (a file or a
shipped sweep's name, e.g. obstacle_offset) replaces the 12-run sweep; the vic-run per point
is then left out.
"""

import contextlib
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from vic.sweeps import engine, spec
from vic.sweeps.run import sweep

SWEEP = """
name = "bench"
base = "give_water"
metrics = ["tracking_rms_pos", "tracking_max_pos"]
[set]
duration = 10.0
[[axes]]
key = "robot.joint_damping"
linspace = [0.0, 0.11, 12]
"""


def runs_only(loaded, folder: Path, dask=None) -> tuple[float, list[dict]]:
    """Seconds for the runs alone (no planning, tables or figures): here, or on `dask`."""
    folder.mkdir(parents=True, exist_ok=True)
    plan = engine.plan(loaded, folder, keep_logs=False)
    store = engine.Store(folder)
    rows = []
    started = time.perf_counter()
    if dask is None:
        engine.run_here(plan, store, rows.append)
    else:
        engine.run_dask(plan, store, rows.append, dask)
    return time.perf_counter() - started, rows


def separate_processes(loaded, folder: Path) -> float:
    """Today's way without sweeps: each point's scenario file run by its own vic-run."""
    folder.mkdir()
    files = []
    for point in loaded.points:
        files.append(folder / f"point{point.index}.toml")
        files[-1].write_text(point.scenario.text)
    started = time.perf_counter()
    for path in files:
        subprocess.run([Path(sys.executable).parent / "vic-run", "run", str(path), "-o",
                        str(path.with_suffix(".mcap"))], check=True, capture_output=True)
    return time.perf_counter() - started


@contextlib.contextmanager
def warm_cluster(folder: Path):
    """A 2-worker cluster in processes of its own (`dask scheduler`, `dask worker`), so that
    no scheduler shares the bench's process while the serial runs are timed; its address."""
    bin_dir, address_file = Path(sys.executable).parent, folder / "scheduler.json"
    procs = [subprocess.Popen([bin_dir / "dask", "scheduler", "--host", "127.0.0.1", "--port",
                               "0", "--no-dashboard", "--scheduler-file", address_file],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        while not address_file.exists() or not address_file.read_text():
            time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        procs.append(subprocess.Popen([bin_dir / "dask", "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
            proc.wait()


def main(rounds: int, name: str | None) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "bench.toml"
        path.write_text(SWEEP)
        loaded = spec.load(name or path)
        sweep(loaded, tmp / "warm-up", in_process=True, progress=False)  # fit and build once
        serial, cold, here, warm, overhead, loops, apart = [], [], [], [], [], [], []
        with warm_cluster(tmp) as address:
            for k in range(rounds):
                started = time.perf_counter()
                sweep(loaded, tmp / f"serial{k}", in_process=True, progress=False)
                serial.append(time.perf_counter() - started)
                started = time.perf_counter()
                sweep(loaded, tmp / f"cold{k}", workers=2, progress=False)
                cold.append(time.perf_counter() - started)
                apart.append(math.nan if name else separate_processes(loaded, tmp / f"apart{k}"))
                here.append(runs_only(loaded, tmp / f"here{k}")[0])
                with engine.client(address, None) as dask:
                    dask.wait_for_workers(2)
                    elapsed, rows = runs_only(loaded, tmp / f"warm{k}", dask)
                warm.append(elapsed)
                if k:  # round 0 warms the workers up
                    overhead += [r["wall_time_s"] - r["loop_time_s"] for r in rows]
                    loops += [r["loop_time_s"] for r in rows]
                print(f"round {k}: whole sweep serial {serial[-1]:.2f} s, on a LocalCluster "
                      f"from its start {cold[-1]:.2f} s; the runs alone serial {here[-1]:.2f} s, "
                      f"on the warm cluster {warm[-1]:.2f} s; a vic-run per point "
                      f"{apart[-1]:.2f} s", flush=True)

    def ratio(a, b):
        return statistics.median(x / y for x, y in zip(a, b))
    print(f"{len(loaded.points)} runs of {loaded.name}, medians: whole sweep serial "
          f"{statistics.median(serial):.2f} s, "
          f"2-worker LocalCluster from its start {statistics.median(cold):.2f} s; runs alone "
          f"serial {statistics.median(here):.2f} s, warm cluster {statistics.median(warm):.2f} s")
    print(f"speed-up (median of per-round ratios): whole sweep, cluster started for it "
          f"{ratio(serial, cold):.2f}; the runs on a warm cluster {ratio(here, warm):.2f}")
    if not name:
        print(f"against a vic-run process per point ({statistics.median(apart):.2f} s): the "
              f"serial sweep {ratio(apart, serial):.2f} times as fast, the LocalCluster from "
              f"its start {ratio(apart, cold):.2f} times")
    if overhead:
        print(f"per-run overhead on a warm worker beyond the loop: median "
              f"{statistics.median(overhead):.3f} s, max {max(overhead):.3f} s "
              f"(loop median {statistics.median(loops):.3f} s)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3, sys.argv[2] if len(sys.argv) > 2 else None)
