"""Run a scenario: the controller FMU and the plant (PyBullet's arm, or the plant FMU), coupled
step by step (docs/scenarios.md).

Each step (Gauss-Seidel, the default): read the plant's joint state, give it to the FMU with the
scripted obstacles and pause flag, read the torque, step the plant with it, then doStep the
FMU. With `[plant] coupling = "jacobi"`, as fixed-step masters do (docs/ssp.md): the plant
steps on the torque the FMU gave after its last step (at the start: its torque of the start
state), the FMU steps on the plant's present state, then its torque is read;
"jacobi-from-zero" starts that exchange from 0 (FMPy's simulate_ssp: the FMU's first step is
given q = dq = 0, the plant's first step no torque). The FMU is the
only controller; the runner scripts the world a block of steps at a time and writes every
step as a row (vic.cosim.row) into a sink: `sink.rows()` are the next rows to fill (to the
end of its chunk), `sink.commit(n)` ends n of them (vic.logs.recorder.Recorder logs them).
The step's FMI calls and its row are made in C (vic.cosim.loop): with the plant FMU, a whole
block at once. The same scenario gives the same rows.
"""

from __future__ import annotations

import functools
import hashlib
import json
import shutil
import signal
import time as clock
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vic import cache, numbers, outputs
from vic.controller.export import export
from vic.cosim.fmu import FmuController
from vic.cosim.clearance import ArmClearance
from vic.cosim.loop import AFTER, BEFORE, FAILED, NOT_FINITE, Loop
from vic.cosim.row import layout
from vic.cosim.script import Script
from vic.cosim.summary import Tally
from vic.errors import RunError
from vic.learning.conditioning import outside
from vic.learning.fitted import fitted_schedule
from vic.learning.options import FitOptions
from vic.learning.schedule import load
from vic.model import cached
from vic.scenario import Scenario
from vic.stop import Stopped, StopRequest

CHUNK = 500  # steps the script is computed for at a time
OBSTACLES_EVERY = 20  # steps between moves of the plant's ghost (visual) obstacle spheres
AWAY = np.array([0.0, 0.0, -50.0])  # m: where a solid obstacle waits while it is not there
# m: the arm's clearance from a solid obstacle, after a step, below which PyBullet's contacts
# of the step are read (above it they are none): it touches at clearances of 0.03 mm and
# less (one_obstacle_solid), vic's and PyBullet's distances agree to 0.4 mm
CONTACT_NEAR = 0.01


@dataclass(frozen=True)
class Setup:
    """What a run needs besides the scenario, made before the loop."""

    scenario: Scenario
    fmi: int
    schedule: Path  # the schedule file the FMU carries
    fmu: Path
    q0: np.ndarray  # (N_JOINTS,) rad, the start configuration
    plant_fmu: Path | None = None  # the plant FMU ([plant] kind = "fmu"), or None: PyBullet

    def tally(self, script: Script) -> Tally:
        """The summary's tally of this run, with what it takes from the schedule: the
        reference's duration and how far outside the demonstrated mouths the mouth it was
        conditioned on lies (0 if inside, or not conditioned)."""
        path = Path(self.schedule)
        stat = path.stat()
        duration, away = _schedule_facts(str(path.resolve()), stat.st_mtime_ns, stat.st_size)
        return Tally(self.scenario, script, duration, away)


@functools.lru_cache(maxsize=64)
def _schedule_facts(path: str, mtime_ns: int, size: int) -> tuple[float, float]:
    """The reference's duration (s) in the schedule file at `path` and how far outside the
    demonstrated mouths (m) the mouth it was conditioned on lies; read once per version of
    the file (a sweep's runs share one)."""
    schedule = load(Path(path))
    conditioned = schedule.meta.get("conditioned")
    region = schedule.meta.get("demonstrated_mouths")
    away = outside(region, np.array(conditioned["mouth"])) if conditioned and region else 0.0
    return float(schedule.t[-1]), float(away)


@dataclass(frozen=True)
class Outcome:
    stop_reason: str  # "completed", "interrupted" or "error: ..."
    wall_time: float  # s, the loop alone (the sink counts the steps)


def prepare_schedule(scenario: Scenario, out: Path) -> Path:
    """The scenario's schedule: its file, or fitted from its demonstrations (once: the fit
    is cached) and copied to `out`, or (mode 0 without either) one that holds the TCP's
    pose at the start configuration (vic.learning.schedule.hold), written to `out`."""
    if scenario.schedule is not None:
        load(scenario.schedule)  # checked, so a bad file fails before the run
        return scenario.schedule
    if scenario.demonstrations is None:
        from vic.learning.schedule import hold, save
        from vic.model.arm import model_of

        robot = scenario.robot
        q0 = scenario.start if scenario.start is not None else np.array(robot.ready)
        pos, quat = (np.array(v).ravel() for v in model_of(robot).tcp_pose(q0))
        return save(hold(pos, quat / np.linalg.norm(quat), scenario.duration,
                         FitOptions.for_robot(robot)), out, scenario.inputs)
    mouth = scenario.conditioned_mouth
    fitted = fitted_schedule(scenario.demonstrations, FitOptions.for_robot(
        scenario.robot, period=scenario.period, split_units=scenario.split_units,
        mouth=None if mouth is None else tuple(float(v) for v in mouth)))
    with outputs.writing(out, scenario.inputs, what="schedule") as partial:
        shutil.copyfile(fitted, partial)
    return out


def start_configuration(scenario: Scenario, schedule_path: Path) -> np.ndarray:
    """The scenario's start, or IK's solution for the schedule's first pose from the robot's
    ready pose (solved once per schedule and model, then taken from vic's cache)."""
    if scenario.start is not None:
        return scenario.start
    robot = scenario.robot
    digest = hashlib.sha256(cached.model_key(robot).encode() + schedule_path.read_bytes())
    path = cache.folder("model") / f"start-{digest.hexdigest()[:16]}.json"
    if not path.exists():
        from vic.model import ik  # CasADi, only when the start is not known yet
        from vic.model.arm import model_of

        schedule = load(schedule_path)
        q, error = ik.solve(model_of(robot), schedule.ref_pos[0], schedule.ref_quat[0],
                            np.array(robot.ready))
        cached.write(path, {"q": q.tolist(), "error": error})
    solved = json.loads(path.read_text())
    q, error = np.array(solved["q"]), solved["error"]
    if error > 1e-6:
        raise RunError(f"{scenario.path}: no joint configuration reaches the reference's "
                       f"first pose (error {error:.2g}); give [robot] start")
    return q


def prepare(scenario: Scenario, fmi: int, output: Path) -> Setup:
    """The schedule and the FMUs (beside `output`) and the start configuration."""
    schedule = prepare_schedule(scenario, output.with_suffix(".vics"))
    fmu = export(schedule, output.with_suffix(f".fmi{fmi}.fmu"), fmi, robot=scenario.robot)
    plant = None
    if scenario.plant == "fmu":
        from vic.plant.export import export_plant

        plant = export_plant(output.with_suffix(f".plant.fmi{fmi}.fmu"), fmi, scenario.robot)
    return Setup(scenario, fmi, schedule, fmu, start_configuration(scenario, schedule), plant)


def _plant(setup: Setup, gui: bool):
    scenario, q0 = setup.scenario, setup.q0
    if setup.plant_fmu is not None:
        if gui:
            raise RunError("the GUI needs the PyBullet plant: the plant FMU draws nothing")
        from vic.cosim.fmu_plant import FmuPlant

        return FmuPlant(setup.plant_fmu, setup.fmi, q0, scenario.robot.torque_limits,
                        time_step=scenario.step, joint_damping=scenario.joint_damping)
    from vic.plant.arm import ArmPlant  # PyBullet, only once a run starts

    wam = ArmPlant(time_step=scenario.step, gui=gui, joint_damping=scenario.joint_damping, q0=q0,
                   robot=scenario.robot)
    for ob in scenario.obstacles:
        centre = ob.centre(0.0) if ob.active(0.0) or not ob.solid else AWAY
        wam.add_obstacle(ob.name, centre, ob.radius, collides=ob.solid)
    for p in scenario.pushes:
        wam.push(p.link, p.force, p.torque, start=p.start, duration=p.duration)
    if scenario.mouth is not None:
        wam.add_head(scenario.mouth)
    if scenario.glass is not None and gui:  # drawn only where someone sees it
        wam.attach_glass(*scenario.glass)
    return wam


def fmu_parameters(scenario: Scenario) -> dict:
    """The FMU parameters a run sets: the mode, the scenario's [controller] values and, with
    [scene] glass, the held glass (whole-arm avoidance keeps it clear too)."""
    glass = {}
    if scenario.glass is not None:
        radius, height, offset, axis = scenario.glass
        glass = {"glass_radius": radius, "glass_height": height, "glass_offset": offset,
                 **{f"glass_axis_{name}": a for name, a in zip("xyz", axis)}}
    return {"mode": scenario.mode, **glass, **mouth_inputs(scenario), **scenario.parameters}


def mouth_inputs(scenario: Scenario) -> dict:
    """The mouth inputs' start values: the mouth the schedule is conditioned on
    (`[controller] condition`), followed by the FMU."""
    mouth = scenario.conditioned_mouth
    if mouth is None:
        return {}
    return {**{f"mouth.{a}": float(v) for a, v in zip("xyz", mouth)}, "mouth.active": True}


@dataclass
class Block:
    """The scripted inputs of steps first .. first + n - 1, as vic.cosim.loop takes them."""

    first: int
    script: np.ndarray  # (n, controller real inputs): every one, q and dq left to the plant
    flags: np.ndarray  # (n, controller Boolean inputs) uint8
    changed: np.ndarray  # (n,) uint8: the Booleans differ from the step before (sent only then)
    paused: np.ndarray  # (n,) uint8
    centres: np.ndarray  # (n, N_OBSTACLES, 3) m
    active: np.ndarray  # (n, N_OBSTACLES) bool
    mouths: np.ndarray | None  # (n, 3) m, the moving mouth, or None
    wrench: np.ndarray | None  # (n, 6) the pushes at the TCP (plant FMU), or None


def block_inputs(controller: FmuController, script: Script, first: int, stop: int,
                 mouth_moves_input: bool) -> Block:
    """The controller's inputs at steps first <= k < stop: its present values (parameters of
    the run, radii, the mouth's start) with the script's obstacles, pauses and mouth."""
    centres, active, pauses, changed = script.steps_and_changes(first, stop)
    mouths = script.mouth(first, stop)
    reals = np.tile(controller.inputs, (stop - first, 1))
    flags = np.tile(controller.bools.astype(np.uint8), (stop - first, 1))
    if script.obstacles:
        for axis, name in enumerate("xyz"):
            reals[:, controller.input_index[f"obstacle.{name}"]] = centres[:, :, axis]
        flags[:, controller.flag_index["obstacle.active"]] = active
    flags[:, controller.flag_index["pause"]] = pauses[:, None]
    if mouths is not None and mouth_moves_input:
        for axis, name in enumerate("xyz"):
            reals[:, controller.input_index[f"mouth.{name}"]] = mouths[:, axis:axis + 1]
    return Block(first, reals, flags, changed.astype(np.uint8),
                 pauses.astype(np.uint8), centres, active, mouths, script.wrench(first, stop))


def simulate(setup: Setup, sink, *, gui: bool = False, progress=None,
             stop: StopRequest | None = None) -> Outcome:
    """Run the loop, a row per step into `sink`; `progress(steps_done)` is called now and
    then. A signal in `stop` (seen at the next step boundary), Ctrl-C and errors of the FMU,
    the log or the plant stop the loop (the rows so far stay)."""
    scenario = setup.scenario
    n = numbers.steps(scenario.duration, scenario.step)
    script = Script(scenario)
    row_of = layout(len(scenario.robot.joint_names))
    stopping = stop if stop is not None else StopRequest()
    controller = wam = None
    reason = "completed"
    started = clock.perf_counter()
    try:
        controller = FmuController(setup.fmu, setup.fmi, fmu_parameters(scenario))
        wam = _plant(setup, gui)
        controller.input("obstacle.radius")[:] = script.radii
        for name, value in mouth_inputs(scenario).items():  # held in the arrays sent each step
            (controller.flag if name == "mouth.active" else controller.input)(name)[:] = value
        fmu_plant = setup.plant_fmu is not None
        c = Loop(controller.unit(), wam.unit() if fmu_plant else None,
                 wam.peak_torque, row_of, state_at=controller.state_at,
                 tau_at=controller.tau_at, step=scenario.step,
                 coupling=scenario.coupling,
                 damping=None if fmu_plant or not wam.joint_damping.any() else wam.joint_damping,
                 solids=None if fmu_plant else _solids(scenario))
        steps = _fmu_plant_steps if fmu_plant else _pybullet_steps(scenario, wam, stopping,
                                                                    controller.out("tau"))
        conditioned = bool(mouth_inputs(scenario))  # the moving mouth goes into the FMU
        def inputs(first: int) -> Block:  # the script a block of steps at a time
            return block_inputs(controller, script, first, min(n, first + CHUNK), conditioned)
        started = clock.perf_counter()
        block = inputs(0)
        while block is not None:
            i, upcoming, end = 0, None, block.first + len(block.paused)
            while i < len(block.paused):
                if stopping.signum:  # at a step boundary: every logged step is whole
                    raise Stopped(stopping.signum)
                rows = sink.rows()[:len(block.paused) - i]
                if not len(rows):  # a sink's bug, not the run's: it would never end
                    raise RuntimeError(f"{type(sink).__name__}.rows() gave no row to fill")
                done, error = steps(c, block, i, rows)
                i += done
                if i == len(block.paused) and end < n and not c.failed and error is None:
                    # the next block now: once the chunk is committed, a sink may add it up
                    # on a helper thread (vic.sweeps.point.RowSink), which would want the GIL
                    # that this Python wants too
                    upcoming = inputs(end)
                sink.commit(done)
                if c.failed:
                    raise (controller if c.failed == "controller" else wam).refused("a step")
                if error is not None:
                    raise error
            if progress is not None:
                progress(end)
            block = upcoming
        if not c.finish():
            raise controller.refused("doStep")
    except Stopped as exc:
        reason = f"interrupted by {signal.Signals(exc.signum).name}"
    except KeyboardInterrupt:
        reason = "interrupted"
    except (RunError, ValueError) as exc:  # the FMU or the log refused, or the plant (bad torque)
        reason = f"error: {exc}"
    finally:
        wall = clock.perf_counter() - started
        if wam is not None:
            wam.close()
        if controller is not None:
            controller.close()
    return Outcome(reason, wall)


def _fmu_plant_steps(c: Loop, block: Block, i: int, rows: np.ndarray):
    """Steps block.first + i onward with the plant FMU, in C: (steps done, None)."""
    wrench = None if block.wrench is None else block.wrench[i:]
    return c.block(block.first + i, block.script[i:], block.flags[i:], block.changed[i:],
                   block.paused[i:], wrench, rows), None


def _solids(scenario: Scenario):
    """vic.cosim.loop.Loop's `solids`: the whole arm's clearance from the solid obstacles,
    which tells the PyBullet loop the steps whose contacts need reading (or None without a
    solid obstacle; a clearance of None, every step, if some collision shape of the URDF is
    not measured)."""
    solid = [ob for ob in scenario.obstacles if ob.solid]
    if not solid:
        return None
    clearance = ArmClearance.of(scenario)
    if clearance is not None and not clearance.covers(scenario.robot.description):
        clearance = None
    return clearance, [ob.radius for ob in solid], CONTACT_NEAR


def _pybullet_steps(scenario: Scenario, wam, stopping: StopRequest, torque: np.ndarray):
    """The steps with the PyBullet plant, in C (vic/cosim/loop.c, pybullet_steps.c) between
    the scene's events, which Python makes: a function of (loop, block, i, rows) that
    returns (steps done, the exception that ended them early or None)."""
    solid = [j for j, ob in enumerate(scenario.obstacles) if ob.solid]
    ghosts = [j for j, ob in enumerate(scenario.obstacles) if not ob.solid]
    names = [ob.name for ob in scenario.obstacles]
    calls = (*wam.stepping_calls([ob.name if ob.solid else None for ob in scenario.obstacles]),
             stopping)
    jacobi = scenario.coupling.startswith("jacobi")

    def steps(c: Loop, block: Block, i: int, rows: np.ndarray):
        # a solid obstacle moves in the plant at the steps it moves or (dis)appears, the head
        # and the ghost spheres (seen) every OBSTACLES_EVERY steps
        placed = np.where(block.active[..., None], block.centres, AWAY)[:, solid]
        moves = np.ones(len(placed), bool)
        moves[1:] = np.any(placed[1:] != placed[:-1], axis=(1, 2))
        every = (block.first + np.arange(len(placed))) % OBSTACLES_EVERY == 0
        events = np.zeros(len(placed), np.uint8)
        events[moves & bool(solid) | every & (block.mouths is not None)] |= BEFORE
        events[every & bool(ghosts)] |= AFTER
        solid_centres = np.ascontiguousarray(block.centres[:, solid]) if solid else None
        c.inputs(block.script, block.flags, block.changed, block.paused, solid_centres, events)
        j = 0
        while j < len(rows):
            if j and stopping.signum:
                return j, Stopped(stopping.signum)
            b = i + j
            if events[b] & BEFORE:
                if block.mouths is not None and every[b]:
                    wam.move_head(block.mouths[b])
                if solid and moves[b]:
                    for o, where in zip(solid, placed[b]):
                        wam.move_obstacle(names[o], where)
            done = c.pybullet_steps(calls, block.first, b, rows[j:])
            wam.advanced(done, c.clipped_steps)
            j += done
            if done and events[i + j - 1] & AFTER:
                for o in ghosts:
                    wam.move_obstacle(names[o], block.centres[i + j - 1, o])
            if c.ended == FAILED:
                return j, None
            if c.ended == NOT_FINITE:  # the plant's own check raises, and says so
                try:
                    wam.step(c.held if jacobi else torque)
                except ValueError as exc:
                    return j, exc
        return len(rows), None
    return steps
