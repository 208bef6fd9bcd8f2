"""Benchmark a full give_water run against a bare PyBullet torque loop, in one process.

    python bench/run_give_water.py [REPEATS]

The run: scenarios/give_water.toml shortened to 10 s at 1 kHz, the FMU through FMPy, logging
on. The bare loop: the same 10 000 steps of getJointStates, setJointMotorControlArray
(TORQUE_CONTROL) and stepSimulation on plant/wam7.urdf, no controller and no log. Both are
timed alternately, REPEATS times; the ratio is the median of the per-pair ratios.
"""

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pybullet

from vic.demos.trajectory import load_folder
from vic.learning.fit import FitOptions, fit_schedule
from vic.model import robot as description
from vic.scenario import load
from vic.workflows.run import run

ROOT = Path(__file__).resolve().parents[1]
STEPS = 10_000


def bare_loop() -> float:
    """Seconds for STEPS steps of a plain PyBullet torque loop."""
    client = pybullet.connect(pybullet.DIRECT)
    robot = pybullet.loadURDF(str(description.URDF_PATH), useFixedBase=True,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    pybullet.setGravity(*description.GRAVITY, physicsClientId=client)
    pybullet.setTimeStep(1e-3, physicsClientId=client)
    joints = list(range(7))
    pybullet.setJointMotorControlArray(robot, joints, pybullet.VELOCITY_CONTROL,
                                       forces=[0.0] * 7, physicsClientId=client)
    for j, q in enumerate(description.READY):
        pybullet.resetJointState(robot, j, q, physicsClientId=client)
    start = time.perf_counter()
    for _ in range(STEPS):
        states = pybullet.getJointStates(robot, joints, physicsClientId=client)
        _ = [s[0] for s in states], [s[1] for s in states]
        pybullet.setJointMotorControlArray(robot, joints, pybullet.TORQUE_CONTROL,
                                           forces=[0.0] * 7, physicsClientId=client)
        pybullet.stepSimulation(physicsClientId=client)
    elapsed = time.perf_counter() - start
    pybullet.disconnect(client)
    return elapsed


def main(repeats: str = "7") -> None:
    scenario = load(ROOT / "scenarios" / "give_water.toml")
    start = time.perf_counter()
    fit_schedule(load_folder(scenario.demonstrations), FitOptions(period=scenario.period))
    fit = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        scenario = dataclasses.replace(scenario, duration=STEPS * scenario.step,
                                       output=Path(tmp) / "give_water.mcap")
        run(scenario)  # warm up: fills the caches (fitted schedule, compiled FMU)
        loops, bares, totals = [], [], []
        for _ in range(int(repeats)):  # alternately, so both see the same machine
            start = time.perf_counter()
            summary = run(scenario)
            totals.append(time.perf_counter() - start)
            loops.append(summary.wall_time)
            bares.append(bare_loop())
    ratios = [a / b for a, b in zip(loops, bares)]
    loop, bare, total, ratio = (statistics.median(x) for x in (loops, bares, totals, ratios))
    print(f"| measure (median of {repeats}) | value |\n|---|---|")
    print(f"| runner loop, 10 s at 1 kHz, logging on | {loop:.3f} s ({1e6 * loop / STEPS:.1f} us/step), "
          f"real-time factor {STEPS * 1e-3 / loop:.1f} |")
    print(f"| whole run: schedule and FMU from the cache, IK, FMU load, loop, log finished | "
          f"{total:.3f} s, real-time factor {STEPS * 1e-3 / total:.1f} |")
    print(f"| bare PyBullet torque loop | {bare:.3f} s ({1e6 * bare / STEPS:.1f} us/step) |")
    print(f"| ratio runner loop / bare loop, per pair | {ratio:.2f} (range {min(ratios):.2f} to "
          f"{max(ratios):.2f}) |")
    print(f"| fitting the schedule from 20 demonstrations (first run only) | {fit:.3f} s |")


if __name__ == "__main__":
    main(*sys.argv[1:])
