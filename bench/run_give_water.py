"""Benchmark a full give_water run against a bare PyBullet torque loop, in one process.

    python bench/run_give_water.py [REPEATS]

The run: scenarios/give_water.toml shortened to 10 s at 1 kHz, the FMU through FMPy, logging
on. The bare loop: the same 10 000 steps of getJointStates, setJointMotorControlArray
(TORQUE_CONTROL) and stepSimulation on plant/wam7.urdf, no controller and no log. Both are
timed alternately, REPEATS times, and the medians are compared.
"""

import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

import pybullet

import plant
from vic.cosim.runner import run
from vic.scenario import load

ROOT = Path(__file__).resolve().parents[1]
STEPS = 10_000


def bare_loop() -> float:
    """Seconds for STEPS steps of a plain PyBullet torque loop."""
    client = pybullet.connect(pybullet.DIRECT)
    robot = pybullet.loadURDF(str(plant.URDF_PATH), useFixedBase=True,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    pybullet.setGravity(*plant.GRAVITY, physicsClientId=client)
    pybullet.setTimeStep(1e-3, physicsClientId=client)
    joints = list(range(7))
    pybullet.setJointMotorControlArray(robot, joints, pybullet.VELOCITY_CONTROL,
                                       forces=[0.0] * 7, physicsClientId=client)
    for j, q in enumerate(plant.READY):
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


def main(repeats: str = "5") -> None:
    scenario = load(ROOT / "scenarios" / "give_water.toml")
    with tempfile.TemporaryDirectory() as tmp:
        scenario = dataclasses.replace(scenario, duration=STEPS * scenario.step,
                                       output=Path(tmp) / "give_water.mcap")
        run(scenario)  # warm up: fits, builds and caches the FMU
        runs, bares, totals = [], [], []
        for _ in range(int(repeats)):
            start = time.perf_counter()
            summary = run(scenario)
            totals.append(time.perf_counter() - start)
            runs.append(summary.wall_time)
            bares.append(bare_loop())
    loop, bare, total = (statistics.median(x) for x in (runs, bares, totals))
    print(f"| measure (median of {repeats}) | value |\n|---|---|")
    print(f"| runner loop, 10 s at 1 kHz with logging | {loop:.3f} s ({1e6 * loop / STEPS:.1f} us/step) |")
    print(f"| real-time factor of the loop | {STEPS * 1e-3 / loop:.1f} |")
    print(f"| whole run incl. fit, IK, FMU load, log finish | {total:.3f} s (real-time factor "
          f"{STEPS * 1e-3 / total:.1f}) |")
    print(f"| bare PyBullet torque loop | {bare:.3f} s ({1e6 * bare / STEPS:.1f} us/step) |")
    print(f"| ratio runner / bare loop | {loop / bare:.2f} |")


if __name__ == "__main__":
    main(*sys.argv[1:])
