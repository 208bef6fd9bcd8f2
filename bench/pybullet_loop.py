"""The co-simulation loop on PyBullet against bare physics: vic's runner loop (the FMU, the
plant, full logging) on give_water (mode 1) and one_obstacle (mode 2), against a bare
PyBullet torque loop of as many steps on the same URDF that reads the joint states, computes
gravity compensation with PyBullet's own calculateInverseDynamics and steps (no controller,
no log; issue 25's target: at most 1.4), and against the run's own physics replayed bare: the
scenario's world as the runner builds it, stepped on the run's logged torques by PyBullet's
calls alone (the joint states read every step and each solid obstacle's contacts at the
steps the runner reads them: where the arm ends the step near one; the same motion,
checked). The bare loop holds the arm still in an empty
world; the replay pays what the run's physics costs (a moving arm, a solid ball near it).
Alternated, ROUNDS rounds; a ratio is the median of the per-round ratios.

    python bench/pybullet_loop.py [ROUNDS] [--markdown]    (default 7 rounds)

The runner loop's time is the run's own loop (summary.wall_time: the steps, from the first
to the handing over of the last chunk to the log's writer); the whole run adds the FMU's
load, the plant's creation and the log's finishing. The runner's steps run in C (vic/cosim/
pybullet_steps.c and loop.c, PyBullet called through Python's C API), the scene's events in
Python: what separates the loop from bare physics is the controller's step, the whole arm's
clearance from a solid obstacle, the row, and handing chunks to the log's writer.
"""

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import pybullet
from report import Table, emit, arguments, ratios, spread

import numpy as np

from vic.cosim import runner
from vic.cosim.clearance import ArmClearance
from vic.cosim.script import Script
from vic.logs.reader import read
from vic.model.robot import GRAVITY
from vic.model.robots import WAM
from vic.scenario import load
from vic.workflows.run import run

SCENARIOS = ("give_water", "one_obstacle")


def bare_loop(steps: int) -> float:
    """Seconds for `steps` steps of a plain PyBullet torque loop with gravity compensation."""
    client = pybullet.connect(pybullet.DIRECT)
    robot = pybullet.loadURDF(str(WAM.urdf), useFixedBase=True,
                              flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    pybullet.setGravity(*GRAVITY, physicsClientId=client)
    pybullet.setTimeStep(1e-3, physicsClientId=client)
    joints = list(range(len(WAM.ready)))
    pybullet.setJointMotorControlArray(robot, joints, pybullet.VELOCITY_CONTROL,
                                       forces=[0.0] * len(joints), physicsClientId=client)
    for j, q in enumerate(WAM.ready):
        pybullet.resetJointState(robot, j, q, physicsClientId=client)
    zero = [0.0] * len(joints)
    start = time.perf_counter()
    for _ in range(steps):
        states = pybullet.getJointStates(robot, joints, physicsClientId=client)
        q = [s[0] for s in states]
        _ = [s[1] for s in states]
        tau = pybullet.calculateInverseDynamics(robot, q, zero, zero, physicsClientId=client)
        pybullet.setJointMotorControlArray(robot, joints, pybullet.TORQUE_CONTROL,
                                           forces=tau, physicsClientId=client)
        pybullet.stepSimulation(physicsClientId=client)
    elapsed = time.perf_counter() - start
    pybullet.disconnect(client)
    return elapsed


def contact_reads(scenario, q: np.ndarray) -> list[bool]:
    """Per step of a run whose logged joint angles are q (steps, N): whether the runner read
    its contacts (the whole arm within runner.CONTACT_NEAR of a solid obstacle after the
    step; the last step's end is not logged: read)."""
    solid = [k for k, ob in enumerate(scenario.obstacles) if ob.solid]
    if not solid:
        return [False] * len(q)
    clearance = ArmClearance(scenario)
    clearance.radii = clearance.radii[solid]
    centres = Script(scenario).steps(0, len(q))[0][:, solid]
    after, _ = clearance.measure(q[1:], centres[:-1])
    return [*(after.min(axis=1) < runner.CONTACT_NEAR).tolist(), True]


def replay(setup: runner.Setup, torques: list, q_end: np.ndarray, reads: list) -> float:
    """Seconds for the run's physics alone: its world (the runner's plant: the robot, the
    obstacles, the head), stepped on `torques` (steps, N) lists, N m, by PyBullet's calls,
    the joint states read each step and every solid obstacle's contacts where `reads`. The
    motion must end at the run's own last logged q, `q_end`."""
    plant = runner._plant(setup, gui=False)
    p, client, robot, joints = plant._p.module, plant._client, plant.robot, plant._joints
    solid = [plant._obstacle(ob.name).body for ob in setup.scenario.obstacles if ob.solid]
    start = time.perf_counter()
    for tau, read_contacts in zip(torques, reads):
        states = p.getJointStates(robot, joints, client)
        q = [s[0] for s in states]
        _ = [s[1] for s in states]
        p.setJointMotorControlArray(robot, joints, p.TORQUE_CONTROL, forces=tau,
                                    physicsClientId=client)
        p.stepSimulation(client)
        if read_contacts:
            for body in solid:
                p.getContactPoints(robot, body, physicsClientId=client)
    elapsed = time.perf_counter() - start
    if not np.array_equal(q, q_end):  # the last step's read: the run's last logged state
        raise AssertionError("the replay left the run's path")
    plant.close()
    return elapsed


def measure(name: str, folder: Path, rounds: int) -> dict[str, list[float]]:
    scenario = dataclasses.replace(load(name), output=folder / f"{name}.mcap")
    steps = round(scenario.duration / scenario.step)
    run(scenario)  # warm up: the caches (fitted schedule, compiled FMU)
    log = read(scenario.output)
    torques, q_end = log.tau.tolist(), log.q[-1]
    reads = contact_reads(scenario, log.q)
    setup = runner.prepare(scenario, 3, scenario.output)
    times = {"loop": [], "run": [], "bare": [], "replay": [], "steps": [steps]}
    for _ in range(rounds):  # alternately, so all see the same machine
        started = time.perf_counter()
        summary = run(scenario)
        times["run"].append(time.perf_counter() - started)
        times["loop"].append(summary.wall_time)
        times["bare"].append(bare_loop(steps))
        times["replay"].append(replay(setup, torques, q_end, reads))
    return times


def main(argv: list[str]) -> None:
    markdown, (rounds,) = arguments(argv, "7")
    rounds = int(rounds)
    table = Table("scenario", "runner loop, logging on", "bare loop", "runner / bare",
                  "the run's physics, replayed bare", "runner / replay", "whole run")
    with tempfile.TemporaryDirectory() as tmp:
        for name in SCENARIOS:
            t = measure(name, Path(tmp), rounds)
            per_step = {key: [1e6 * x / t["steps"][0] for x in t[key]]
                        for key in ("loop", "bare", "replay")}
            table.add(f"{name} ({t['steps'][0]} steps)", spread(per_step["loop"], "us/step", 1),
                      spread(per_step["bare"], "us/step", 1), ratios(t["loop"], t["bare"]),
                      spread(per_step["replay"], "us/step", 1), ratios(t["loop"], t["replay"]),
                      spread(t["run"], "s"))
    emit(__file__, __doc__, [table], markdown)


if __name__ == "__main__":
    main(sys.argv[1:])
