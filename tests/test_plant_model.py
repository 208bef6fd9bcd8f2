"""The plant FMU's model (plant/fmu_src/plant.c and its generated dynamics), compiled here and
called through ctypes, against the PyBullet plant: the same torques in closed loop and the same
push at the TCP give the same joint trajectory (Bullet's Featherstone step is semi-implicit
Euler too); torques clip at the peak torques; the joint-limit stops hold; a bad step changes
nothing."""

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from vic import resources
from vic.model.arm import model_of
from vic.model.robots import PANDA, WAM
from vic.plant import codegen
from vic.plant.arm import ArmPlant

SOURCES = Path(resources.path("vic.plant", "fmu_src"))
FLAGS = ["-std=c99", "-O2", "-fPIC", "-Wall", "-Wextra", "-Werror", "-pedantic"]


def _plant_type(n):
    class Plant(ctypes.Structure):  # plant.h's Plant
        _fields_ = [("q", ctypes.c_double * n), ("dq", ctypes.c_double * n),
                    ("tau", ctypes.c_double * n), ("wrench", ctypes.c_double * 6),
                    ("damping", ctypes.c_double * n), ("gravity", ctypes.c_double * 3),
                    ("stop_stiffness", ctypes.c_double),
                    ("stop_damping", ctypes.c_double), ("internal_step", ctypes.c_double),
                    ("time", ctypes.c_double), ("saturated", ctypes.c_bool * n)]
    return Plant


@pytest.fixture(scope="module", params=["wam", "panda"])
def built(request, tmp_path_factory):
    """(robot, library, Plant type): the model compiled for the robot, its dynamics generated
    (the WAM's are the shipped ones, which must be current)."""
    if not shutil.which("cc"):
        pytest.skip("needs a C compiler")
    robot = {"wam": WAM, "panda": PANDA}[request.param]
    tmp = tmp_path_factory.mktemp(robot.name)
    shutil.copy(SOURCES / "plant.c", tmp)
    shutil.copy(SOURCES / "plant.h", tmp)
    shutil.copy(resources.fmu_sources() / "fmu_common.h", tmp)  # (the contract's VarInfo)
    generated = codegen.write(tmp / "generated", robot)
    if robot is WAM:
        for path in generated:
            assert path.read_text() == (SOURCES / "generated" / path.name).read_text(), \
                f"{path.name} is stale: run `vic-run codegen`"
    objects = []
    for source, flags in ((tmp / "plant.c", FLAGS),
                          (tmp / "generated" / "plant_dynamics.c", FLAGS + ["-Wno-unused-parameter"])):
        objects.append(tmp / f"{source.stem}.o")
        subprocess.run(["cc", *flags, f"-I{tmp}", "-c", str(source), "-o", str(objects[-1])],
                       check=True)
    library = tmp / "libplant.so"
    subprocess.run(["cc", "-shared", *map(str, objects), "-lm", "-o", str(library)], check=True)
    lib = ctypes.CDLL(str(library))
    lib.plant_do_step.restype = ctypes.c_bool
    return robot, lib, _plant_type(len(robot.ready))


def _start(built, q0, damping=0.0):
    robot, lib, plant_type = built
    p = plant_type()
    lib.plant_start(ctypes.byref(p), (ctypes.c_double * len(q0))(*q0))
    for j in range(len(q0)):
        p.damping[j] = damping
    return p


def _step(built, p, h=1e-3):
    return built[1].plant_do_step(ctypes.byref(p), ctypes.c_double(h))


def _tcp(built, p):
    pos, quat = (ctypes.c_double * 3)(), (ctypes.c_double * 4)()
    built[1].plant_tcp_pose(ctypes.byref(p), pos, quat)
    return np.array(pos), np.array(quat)


def test_the_same_torques_and_push_move_it_as_pybullet(built):
    """2 s of a PD law to a target off the ready pose, each plant fed the torque of its own
    state, a 10 N push and a 1 N m twist at the TCP from 0.5 to 0.8 s."""
    robot = built[0]
    model = model_of(robot)
    q0 = np.array(robot.ready)
    n = len(q0)
    target = np.clip(q0 + 0.25 * np.sin(np.arange(1, n + 1)), model.lower, model.upper)
    kp, kd = 2.0 * model.peak_torque, 0.1 * model.peak_torque  # N m/rad, N m s/rad

    def law(q, dq):
        return np.array(model.gravity(q)).ravel() + kp * (target - q) - kd * dq

    force, torque = np.array([10.0, -5.0, 3.0]), np.array([0.0, 1.0, 0.0])
    bullet = ArmPlant(q0=q0, joint_damping=0.1, robot=robot)
    bullet.push(robot.tool_link, force, torque, start=0.5, duration=0.3)
    mine = _start(built, q0, damping=0.1)
    worst, tcp = 0.0, 0.0
    for k in range(2000):
        bullet.step(law(*bullet.state()))
        mine.tau[:] = law(np.array(mine.q), np.array(mine.dq))
        mine.wrench[:] = np.concatenate([force, torque]) if 500 <= k < 800 else np.zeros(6)
        assert _step(built, mine)
        worst = max(worst, np.abs(bullet.state()[0] - np.array(mine.q)).max())
        tcp = max(tcp, np.linalg.norm(bullet.tcp_pose()[0] - _tcp(built, mine)[0]))
    assert worst < 1e-8 and tcp < 1e-6
    assert mine.time == pytest.approx(2.0)
    assert np.abs(np.array(mine.q) - q0).max() > 0.05  # it did move


def test_torques_clip_at_the_peak_torques(built):
    robot, lib, _ = built
    effort = model_of(robot).peak_torque
    p = _start(built, np.array(robot.ready))
    p.tau[:] = 2 * effort
    p.tau[0] = 0.5 * effort[0]
    held = _start(built, np.array(robot.ready))
    held.tau[:] = effort
    held.tau[0] = 0.5 * effort[0]
    assert _step(built, p) and _step(built, held)
    assert list(p.saturated) == [False] + [True] * (len(effort) - 1)
    assert np.array_equal(np.array(p.q), np.array(held.q))


def test_the_stops_hold_the_joints_near_their_limits(built):
    """Driven into its upper limit by a torque a tenth of its peak, each joint stops within
    a few mrad past it (a 1e4 N m/rad spring) and comes to rest."""
    robot = built[0]
    model = model_of(robot)
    q0 = np.clip(np.array(robot.ready), model.lower + 0.05, model.upper - 0.05)
    q0[1] = model.upper[1] - 0.01
    p = _start(built, q0)
    for _ in range(3000):
        p.tau[:] = np.array(model.gravity(np.array(p.q))).ravel()
        p.tau[1] += 0.1 * model.peak_torque[1]
        assert _step(built, p)
    beyond = p.q[1] - model.upper[1]
    assert 0 < beyond < 0.1 * model.peak_torque[1] / 1e4 + 1e-3 and abs(p.dq[1]) < 1e-3


@pytest.mark.parametrize("h", [0.0, -1e-3, float("nan"), float("inf"), 1e4])
def test_a_bad_step_is_refused_and_changes_nothing(built, h):
    robot = built[0]
    p = _start(built, np.array(robot.ready))
    p.tau[:] = [1.0] * len(robot.ready)
    before = bytes(p)
    assert not _step(built, p, h)
    assert bytes(p) == before


def test_a_state_that_would_not_be_finite_is_refused(built):
    robot = built[0]
    p = _start(built, np.array(robot.ready))
    p.dq[0] = float("inf")
    before = bytes(p)
    assert not _step(built, p)
    assert bytes(p) == before
