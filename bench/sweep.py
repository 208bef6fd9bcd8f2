"""Benchmark a sweep: serial in one process against a 2-worker Dask LocalCluster.

    python bench/sweep.py [ROUNDS]

The sweep: 12 runs of give_water shortened to 10 s (1 kHz, mode 1), one per joint damping.
Each round times the serial sweep (--in-process) and the LocalCluster sweep alternately,
each into a fresh folder; the cluster is timed twice: from its start (what `vic-run sweep`
costs) and warm (the cluster and its workers up already, as on a real cluster). The speed-up
is the median of the per-round ratios. Each round also runs the 12 points as today without a
sweep: a `vic-run run` process per point's scenario file, one after another. The per-run overhead is each run's wall time on a warm
worker (its second and later runs) less its co-simulation loop: the task's unpickling, the FMU
load and instantiation, the plant's creation, the summary and the row.
"""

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


def warm_cluster(loaded, folder: Path, dask) -> tuple[float, list[dict]]:
    plan = engine.plan(loaded, folder, keep_logs=False)
    store = engine.Store(folder)
    rows = []
    started = time.perf_counter()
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


def main(rounds: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "bench.toml"
        path.write_text(SWEEP)
        loaded = spec.load(path)
        sweep(loaded, tmp / "warm-up", in_process=True, progress=False)  # fit and build once
        serial, cold, warm, overhead, loops, apart = [], [], [], [], [], []
        with engine.client(None, 2) as dask:
            for k in range(rounds):
                started = time.perf_counter()
                sweep(loaded, tmp / f"serial{k}", in_process=True, progress=False)
                serial.append(time.perf_counter() - started)
                started = time.perf_counter()
                sweep(loaded, tmp / f"cold{k}", workers=2, progress=False)
                cold.append(time.perf_counter() - started)
                apart.append(separate_processes(loaded, tmp / f"apart{k}"))
                elapsed, rows = warm_cluster(loaded, tmp / f"warm{k}", dask)
                warm.append(elapsed)
                if k:  # round 0 warms the workers up
                    overhead += [r["wall_time_s"] - r["loop_time_s"] for r in rows]
                    loops += [r["loop_time_s"] for r in rows]
                print(f"round {k}: serial {serial[-1]:.2f} s, LocalCluster from its start "
                      f"{cold[-1]:.2f} s, warm {warm[-1]:.2f} s; a vic-run per point "
                      f"{apart[-1]:.2f} s", flush=True)
    print(f"12 runs of 10 s: serial {statistics.median(serial):.2f} s, 2-worker LocalCluster "
          f"{statistics.median(cold):.2f} s from its start, {statistics.median(warm):.2f} s warm")
    print(f"speed-up (median of per-round ratios): from its start "
          f"{statistics.median(s / c for s, c in zip(serial, cold)):.2f}, warm "
          f"{statistics.median(s / w for s, w in zip(serial, warm)):.2f}")
    print(f"against a vic-run process per point ({statistics.median(apart):.2f} s): the "
          f"serial sweep {statistics.median(a / s for a, s in zip(apart, serial)):.2f} times "
          f"as fast, the LocalCluster from its start "
          f"{statistics.median(a / c for a, c in zip(apart, cold)):.2f} times")
    if overhead:
        print(f"per-run overhead on a warm worker beyond the loop: median "
              f"{statistics.median(overhead):.3f} s, max {max(overhead):.3f} s "
              f"(loop median {statistics.median(loops):.3f} s)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 3)
