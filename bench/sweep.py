"""A sweep serial in one process against 2 Dask workers (issue 25's target: the runs on a warm
2-worker cluster at least 1.7 times as fast as serial, on obstacle_offset).

    python bench/sweep.py [ROUNDS] [SWEEP] [--markdown]    (default 3 rounds, the 12-run sweep)

The sweep: 12 runs of give_water shortened to 10 s (1 kHz, mode 1), one per joint damping.
Each round times, each into a fresh folder: the whole sweep serial (--in-process) and on a
2-worker LocalCluster started for it (what `vic-run sweep` costs, start and close included),
then the runs alone (no planning, tables or figures) serial and on a warm 2-worker cluster
(up already, as a real cluster is: `dask scheduler` and `dask worker` in processes of their
own), and the 12 points as today without a sweep: a `vic-run run` process per point's
scenario file, one after another. A first round, not counted, warms the workers up (their
first runs import vic and PyBullet and unpack the FMUs). The speed-ups are medians of the
per-round ratios. The per-run overhead is each run's wall time on a warm worker less its
co-simulation loop: the task's unpickling, the FMU load and instantiation, the plant's
creation, the summary and the row. SWEEP (a file or a shipped sweep's name, e.g.
obstacle_offset) replaces the 12-run sweep and times only the runs alone, serial and on the
warm cluster (a large sweep's whole-sweep rounds would take long).

Two simulations at once on a 2-core machine run slower each than one alone, so a 2-worker
cluster gains less than 2 there, varying with the machine's load. The machine's own ceiling
is measured beside it: the same runs on 2 plain processes (a pool of two, warm, each handed
the next run as it finishes one; no scheduler, no Dask), and each run's loop serial and on
the warm cluster.
"""

import concurrent.futures
import contextlib
import json
import multiprocessing
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from report import Table, arguments, emit, ratios, spread

from vic.sweeps import engine, heap, spec
from vic.sweeps.point import install, run_task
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


def runs_only(loaded, folder: Path, dask=None, pool=None) -> tuple[float, list[dict]]:
    """Seconds for the runs alone (no planning, tables or figures), and their rows: here, on
    `dask`, or on a `pool` of plain processes (concurrent.futures)."""
    folder.mkdir(parents=True, exist_ok=True)
    plan = engine.plan(loaded, folder, keep_logs=False)
    store = engine.Store(folder)
    install(plan.files)  # as run_here and Dask's plugin do, before the clock starts
    rows = []
    started = time.perf_counter()
    if pool is not None:
        rows = [store.append(row) for row in pool.map(run_task, plan.tasks)]
    elif dask is None:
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


def main(argv: list[str]) -> None:
    markdown, (rounds, name) = arguments(argv, "3", "")
    rounds = int(rounds)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "bench.toml"
        path.write_text(SWEEP)
        loaded = spec.load(name or path)
        sweep(loaded, tmp / "warm-up", in_process=True, progress=False)  # fit and build once
        serial, cold, here, warm, overhead, loops, apart = [], [], [], [], [], [], []
        plain, here_loops = [], []
        spawn = multiprocessing.get_context("spawn")  # the client's threads are no fork's
        pool = concurrent.futures.ProcessPoolExecutor(2, mp_context=spawn, initializer=heap.keep)
        with pool, warm_cluster(tmp) as address:
            for k in range(rounds + 1):  # round 0 warms the workers up: not counted
                if not name:
                    started = time.perf_counter()
                    sweep(loaded, tmp / f"serial{k}", in_process=True, progress=False)
                    serial.append(time.perf_counter() - started)
                    started = time.perf_counter()
                    sweep(loaded, tmp / f"cold{k}", workers=2, progress=False)
                    cold.append(time.perf_counter() - started)
                    apart.append(separate_processes(loaded, tmp / f"apart{k}"))
                elapsed, serial_rows = runs_only(loaded, tmp / f"here{k}")
                here.append(elapsed)
                plain.append(runs_only(loaded, tmp / f"plain{k}", pool=pool)[0])
                with engine.client(address, None) as dask:
                    dask.wait_for_workers(2)
                    elapsed, rows = runs_only(loaded, tmp / f"warm{k}", dask)
                warm.append(elapsed)
                if k:
                    overhead += [r["wall_time_s"] - r["loop_time_s"] for r in rows]
                    loops += [r["loop_time_s"] for r in rows]
                    here_loops += [r["loop_time_s"] for r in serial_rows]
                print(f"round {k} done", file=sys.stderr, flush=True)
    serial, cold, here, warm, apart, plain = (times[1:] for times in
                                              (serial, cold, here, warm, apart, plain))
    table = Table(f"{len(loaded.points)} runs of {loaded.name}", "time",
                  "speed-up against serial")
    if not name:
        table.add("whole sweep, serial (--in-process)", spread(serial, "s", 2), "")
        table.add("whole sweep, a 2-worker LocalCluster started for it", spread(cold, "s", 2),
                  ratios(serial, cold))
    table.add("the runs alone, serial", spread(here, "s", 2), "")
    table.add("the runs alone, on 2 plain processes (the machine's ceiling)",
              spread(plain, "s", 2), ratios(here, plain))
    table.add("the runs alone, on a warm 2-worker cluster", spread(warm, "s", 2),
              ratios(here, warm))
    if not name:
        table.add("a `vic-run run` process per point", spread(apart, "s", 2),
                  ratios(serial, apart))
    parts = [table]
    if overhead:
        parts.append(f"Per run on a warm worker, beyond its loop: {spread(overhead, 's')} "
                     f"(its loop {spread(loops, 's')}; the same loops serial: "
                     f"{spread(here_loops, 's')}). The warm cluster's time over the plain "
                     f"processes': {ratios(warm, plain)}.")
    emit(__file__, __doc__, parts, markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
