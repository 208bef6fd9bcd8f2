"""A logged run of a scenario: prepare it (fit the schedule, build the FMU, solve the start
configuration), co-simulate it (vic.cosim.runner) and record every step to MCAP
(vic.logs.recorder), with the run's summary and stop reason in the log's metadata."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

import vic
from vic import numbers, outputs
from vic.controller import gains
from vic.cosim import runner
from vic.cosim.clearance import ArmClearance
from vic.cosim.script import Script
from vic.cosim.summary import Summary
from vic.errors import InputError, RunError
from vic.learning.schedule import load as load_schedule
from vic.logs import size
from vic.logs import topics as T
from vic.logs.ellipsoid import ellipsoid_scale
from vic.logs.recorder import Recorder
from vic.model import cached
from vic.scenario import Scenario
from vic.stop import StopRequest


def _ellipsoid_scale(robot) -> float:
    """m per N/m of the robot's stiffness ellipsoid (the WAM's 1e-4, the others' scaled)."""
    return ellipsoid_scale(gains.scale(robot)["pos"])


def writer_init(scenario: Scenario, script: Script, reference=None) -> dict:
    """What the log's writer process needs besides the rows (vic.logs.writer_process);
    `reference`: the schedule's reference positions (P, 3) m, drawn as its path."""
    robot = scenario.robot
    links, link_frames = cached.link_frames(robot)
    return {"urdf": robot.description, "joint_names": list(robot.joint_names),
            "ellipsoid_scale": _ellipsoid_scale(robot),
            "base_link": robot.base_link, "step_ns": int(round(scenario.step * 1e9)),
            "step": scenario.step, "mode": scenario.mode, "links": links,
            "link_frames": link_frames,
            "obstacles": [(ob.name, ob.radius) for ob in scenario.obstacles],
            "clearance": ArmClearance.of(scenario),
            "script": script.steps,
            "reference_path": None if reference is None else _thinned(reference),
            "pushes": [{"link": p.link, "start": p.start, "duration": p.duration,
                        "force": p.force.tolist(), "torque": p.torque.tolist()}
                       for p in scenario.pushes]}


def _thinned(points: np.ndarray) -> np.ndarray:
    """At most REFERENCE_POINTS of `points` (n, 3), evenly spaced, the last one kept."""
    keep = np.unique(np.linspace(0, len(points) - 1, min(len(points), T.REFERENCE_POINTS))
                     .round().astype(int))
    return points[keep]


def run(scenario: Scenario, *, fmi: int = 3, output: str | Path | None = None, gui: bool = False,
        progress=None, stop: StopRequest | None = None) -> Summary:
    """Run the scenario and write its log (default: the scenario's output); return its
    summary. `progress(steps_done)` is called now and then; a signal in `stop`
    (vic.stop.stop_on_signals) ends the loop at a step boundary, and the log is finished."""
    output = check_outputs(scenario, Path(output) if output else scenario.output)
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RunError(f"{output}: cannot write the run's files: {exc.filename}: "
                       f"{exc.strerror}") from None
    return record(runner.prepare(scenario, fmi, output), output, gui=gui, progress=progress,
                  stop=stop)


def check_outputs(scenario: Scenario, output: Path) -> Path:
    """The log file to write (a symlink's target), checked before any work with its
    siblings, the schedule and the FMU: none may be a folder, a device or one of the
    scenario's inputs (vic.outputs); the log is written as the run goes, so it must be a
    regular file. InputError otherwise."""
    outputs.check(output, scenario.inputs, what="log", stream=True)
    if output.suffix != ".mcap":
        raise InputError(f"{output}: the log's file name must end in .mcap (its schedule "
                         "and FMU are written beside it as .vics and .fmi3.fmu)")
    size.check_room(output, numbers.steps(scenario.duration, scenario.step),
                    len(scenario.obstacles))
    written = [output.with_suffix(".fmi3.fmu"), output.with_suffix(".fmi2.fmu")]
    if scenario.schedule is None:  # a fitted (or holding) schedule is written beside the log
        written.append(output.with_suffix(".vics"))
    if scenario.plant == "fmu":
        written += [output.with_suffix(".plant.fmi3.fmu"), output.with_suffix(".plant.fmi2.fmu")]
    for sibling in written:
        outputs.check(sibling, scenario.inputs, what="run's file")
    return output


def record(setup: runner.Setup, output: Path, *, gui: bool = False, progress=None,
           stop: StopRequest | None = None, on_chunk=None) -> Summary:
    """Co-simulate a prepared run and log it to `output`; `on_chunk(start, rows)` sees every
    chunk of rows, as the summary's tally does (vic.logs.recorder)."""
    scenario, fmi = setup.scenario, setup.fmi
    script = Script(scenario)
    # The recorder forks its writer now, before the FMU and PyBullet are loaded.
    metadata = {
        "scenario": scenario.text, "scenario_path": str(scenario.path),
        "vic_version": vic.__version__, "fmi_version": str(fmi),
        "fmu_sha256": hashlib.sha256(setup.fmu.read_bytes()).hexdigest(),
        "schedule_sha256": hashlib.sha256(setup.schedule.read_bytes()).hexdigest(),
        "robot": json.dumps({"name": scenario.robot.name, "base_link": scenario.robot.base_link,
                             "tool_link": scenario.robot.tool_link,
                             "ellipsoid_scale": _ellipsoid_scale(scenario.robot)}),
        "step": repr(scenario.step), "plant": scenario.plant}
    if scenario.overrides:  # vic-run run --set: the scenario text above has them applied
        metadata["overrides"] = json.dumps(list(scenario.overrides))
    reference = load_schedule(setup.schedule).ref_pos
    # The summary's tally runs in the process that waits for the other: PyBullet's loop is
    # the slower, so the writer tallies; the plant FMU's loop waits for the writer, so it does.
    recorder = Recorder(output, writer_init(scenario, script, reference), metadata,
                        on_chunk=on_chunk, tally=setup.tally(script),
                        tally_in_writer=setup.plant_fmu is None)
    if stop is not None:
        stop.deferred = True  # from now on a signal ends the loop, and the log is finished
    outcome = runner.Outcome("crashed", 0.0)  # what the log says if the loop itself fails
    try:
        outcome = runner.simulate(setup, recorder, gui=gui, progress=progress, stop=stop)
    finally:
        summary = recorder.close({"stop_reason": outcome.stop_reason}, outcome.wall_time)
    return summary
