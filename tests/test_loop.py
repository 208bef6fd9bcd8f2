"""The runner's step in C (vic/cosim/loop.c): the rows it writes are those of the same loop
written out in Python on FMPy's units, and a unit that refuses mid-run ends the run there
with what it said, the steps before it logged."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from vic.cosim import runner
from vic.cosim.fmu import FmuController
from vic.cosim.row import layout
from vic.cosim.script import Script
from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run

ROOT = Path(__file__).resolve().parents[1]


class Keep:
    """A sink that keeps every row."""

    def __init__(self, steps: int, width: int):
        self.kept, self.count = np.full((steps, width), np.nan), 0

    def rows(self):
        return self.kept[self.count:self.count + 7]  # short chunks: the blocks split

    def commit(self, n=1):
        self.count += n


def _scenario(tmp_path, plant, name="one_obstacle", duration=0.6, overrides=()):
    scenario = load(ROOT / "scenarios" / f"{name}.toml",
                    overrides=[f'plant.kind="{plant}"', *overrides])
    return dataclasses.replace(scenario, duration=duration, output=tmp_path / f"{name}.mcap")


def _python_rows(setup, steps: int) -> np.ndarray:
    """The loop as vic ran it before its step moved to C: Gauss-Seidel, every FMI call from
    Python through FMPy's units (vic.cosim.fmu.FmuController, the plant's step)."""
    scenario = setup.scenario
    script, row_of = Script(scenario), layout(len(scenario.robot.joint_names))
    controller = FmuController(setup.fmu, setup.fmi, runner.fmu_parameters(scenario))
    plant = runner._plant(setup, gui=False)
    controller.input("obstacle.radius")[:] = script.radii
    centres, active, pauses, changed = script.steps_and_changes(0, steps)
    rows = np.zeros((steps, row_of.width))
    for k in range(steps):
        qdq = plant.state_vector()
        controller.joint_state[:] = qdq
        for axis, name in enumerate("xyz"):
            controller.input(f"obstacle.{name}")[:] = centres[k, :, axis]
        controller.flag("obstacle.active")[:] = active[k]
        controller.flag("pause")[0] = pauses[k]
        controller.evaluate(bool(changed[k]))
        report = plant.step(controller.out("tau"))
        controller.do_step(k * scenario.step, scenario.step)
        row = rows[k]
        row[row_of.span("q", "dq")] = qdq
        row[row_of["applied"]] = report.applied
        row[row_of.outputs] = controller.outputs
        row[row_of["saturated"]] = controller.saturated or report.any_saturated
        row[row_of["paused"]] = pauses[k]
    plant.close()
    controller.close()
    return rows


@pytest.mark.parametrize("plant", ["pybullet", "fmu"])
def test_its_rows_are_the_python_loops_bit_for_bit(tmp_path, plant):
    # a ball on the path (obstacle inputs), the torque limit hit (saturation), a pause
    scenario = _scenario(tmp_path, plant, overrides=[
        "obstacles[0].solid=false", "controller.torque_limit=[10, 10, 10, 10, 1, 1, 0.5]",
        "pauses=[{start=0.2, duration=0.1}]"])
    setup = runner.prepare(scenario, 3, scenario.output)
    steps = 600
    sink = Keep(steps, layout(7).width)
    assert runner.simulate(setup, sink).stop_reason == "completed"
    reference = _python_rows(setup, steps)
    assert sink.count == steps
    assert reference[:, layout(7)["saturated"]].any() and reference[:, layout(7)["paused"]].any()
    assert sink.kept.tobytes() == reference.tobytes()


def test_with_joint_damping_and_a_push_its_pybullet_rows_are_the_plants_own_steps(tmp_path):
    """The C loop's torque less the joint damping and the plant's push before each step
    (vic/cosim/pybullet_steps.c) are ArmPlant.step's, bit for bit."""
    scenario = _scenario(tmp_path, "pybullet", duration=0.4, overrides=[
        "obstacles[0].solid=false", "robot.joint_damping=0.8",
        'pushes=[{link="wam_link4", force=[0, 25, 0], torque=[0, 0, 2], start=0.1, '
        'duration=0.15}]'])
    setup = runner.prepare(scenario, 3, scenario.output)
    sink = Keep(400, layout(7).width)
    assert runner.simulate(setup, sink).stop_reason == "completed"
    reference = _python_rows(setup, 400)
    pushed = reference[:, layout(7)["q"]]
    assert not np.allclose(pushed[250], _python_rows(dataclasses.replace(
        setup, scenario=dataclasses.replace(scenario, pushes=())), 400)[250, layout(7)["q"]])
    assert sink.kept.tobytes() == reference.tobytes()


def test_without_pythons_headers_the_loop_says_what_to_install(monkeypatch, tmp_path):
    from vic.controller import export

    monkeypatch.setattr(export.sysconfig, "get_paths", lambda: {"include": str(tmp_path)})
    with pytest.raises(export.ExportError, match="Python's C headers .* python3-dev"):
        export._python_flags()


def _poisoned_steps(at: int):
    real = Script.steps

    def steps(self, start, stop):  # an obstacle's centre not finite from step `at` on
        centres, active, paused = real(self, start, stop)
        centres[max(at - start, 0):, 0, 0] = np.nan
        return centres, active, paused
    return steps


@pytest.mark.parametrize("plant", ["pybullet", "fmu"])
@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_a_controller_refusing_mid_run_ends_it_there(tmp_path, monkeypatch, plant, coupling):
    scenario = _scenario(tmp_path, plant, overrides=["obstacles[0].solid=false",
                                                     f'plant.coupling="{coupling}"'])
    monkeypatch.setattr(Script, "steps", _poisoned_steps(437))
    summary = run(scenario)
    assert summary.stop_reason.startswith("error: ") and "must be finite" in summary.stop_reason
    assert summary.steps == read(scenario.output).q.shape[0] == 437


def test_a_torque_that_is_not_finite_ends_the_pybullet_run_with_the_plants_refusal(
        tmp_path, monkeypatch):
    """loop.c's PyBullet step checks the torque the plant is to step on (with Jacobi coupling
    the one held from the last exchange, poisoned here after step 300) before the plant
    steps, and the run ends with the plant's own refusal, the steps before it logged."""
    from vic.cosim.loop import Loop

    scenario = _scenario(tmp_path, "pybullet", "give_water",
                         overrides=['plant.coupling="jacobi"'])
    real = Loop.pybullet_steps

    def steps(self, calls, first, b, rows):  # a call over step 300 ends there, poisoned
        k = first + b
        done = real(self, calls, first, b, rows[:301 - k] if k <= 300 < k + len(rows) else rows)
        if k + done == 301:
            self.held[2] = np.inf
        return done
    monkeypatch.setattr(Loop, "pybullet_steps", steps)
    summary = run(scenario)
    assert summary.stop_reason.startswith("error: tau must be 7 finite torques")
    assert summary.steps == read(scenario.output).q.shape[0] == 301


def test_the_plant_fmu_refusing_mid_run_ends_it_there(tmp_path, monkeypatch):
    scenario = _scenario(tmp_path, "fmu", "give_water")
    real = Script.wrench

    def wrench(self, start, stop):  # a push that is not finite from step 250 on
        out = np.zeros((stop - start, 6)) if real(self, start, stop) is None else real(
            self, start, stop)
        out[max(250 - start, 0):, 0] = np.nan
        return out
    monkeypatch.setattr(Script, "wrench", wrench)
    summary = run(scenario)
    assert summary.stop_reason.startswith("error: the plant FMU: ")
    assert "force" in summary.stop_reason
    assert summary.steps == read(scenario.output).q.shape[0] == 250


def test_fmus_in_kept_folders_serve_the_next_run_the_same(tmp_path):
    """A sweep's runs share extracted FMUs: the second run reuses the first's loaded
    libraries (vic.cosim.fmu's spares) and gives the same rows."""
    import zipfile

    from vic.cosim import fmu as units

    scenario = _scenario(tmp_path, "fmu", overrides=["obstacles[0].solid=false"])
    setup = runner.prepare(scenario, 3, scenario.output)
    folders = []
    for name, path in (("controller", setup.fmu), ("plant", setup.plant_fmu)):
        folders.append(tmp_path / name)
        zipfile.ZipFile(path).extractall(folders[-1])
    kept = dataclasses.replace(setup, fmu=folders[0], plant_fmu=folders[1])
    runs = []
    for _ in range(2):
        runs.append(Keep(600, layout(7).width))
        assert runner.simulate(kept, runs[-1]).stop_reason == "completed"
        spares = {key[3]: len(v) for key, v in units._SPARE.items()
                  if key[0] in {str(f.resolve()) for f in folders}}
        assert spares == {"controller": 1, "plant": 1}  # one object each, back after the run
    assert runs[0].kept.tobytes() == runs[1].kept.tobytes()


@pytest.mark.parametrize("coupling", ["gauss-seidel", "jacobi"])
def test_contacts_read_only_near_a_solid_obstacle_are_those_read_every_step(
        tmp_path, monkeypatch, coupling):
    """The PyBullet loop reads a step's contacts only where the whole arm's clearance from a
    solid obstacle (vic/cosim/clearance.c, after the step) is below runner.CONTACT_NEAR: the
    rows are those of reading them at every step, bit for bit, through the arm's touching the
    ball (one_obstacle_solid, from 1.23 s), with far fewer reads."""
    from vic.cosim.loop import Loop

    scenario = dataclasses.replace(_scenario(tmp_path, "pybullet", "one_obstacle_solid", 2.0),
                                   coupling=coupling)
    setup = runner.prepare(scenario, 3, scenario.output)
    width = layout().width
    reads = {}  # loop -> its contact reads
    real = Loop.pybullet_steps

    def steps(self, *args):
        done = real(self, *args)
        reads[self] = self.contact_reads
        return done
    monkeypatch.setattr(Loop, "pybullet_steps", steps)
    gated = Keep(2000, width)
    assert runner.simulate(setup, gated).stop_reason == "completed"
    gated_reads = sum(reads.values())
    solids = runner._solids
    monkeypatch.setattr(runner, "_solids", lambda s: (None, *solids(s)[1:]))  # not measured
    every = Keep(2000, width)
    assert runner.simulate(setup, every).stop_reason == "completed"
    assert sum(reads.values()) - gated_reads == 2000  # every step read
    contact = layout()["contact"]
    assert (every.kept[:, contact] > 0).any(axis=1).sum() > 300  # it touches
    np.testing.assert_array_equal(gated.kept.view(np.uint64), every.kept.view(np.uint64))
    assert gated_reads < 1200  # far from the ball until it nears it


def test_a_sink_that_gives_no_row_to_fill_is_a_bug_said_at_once(tmp_path):
    scenario = _scenario(tmp_path, "fmu", overrides=["obstacles[0].solid=false"])
    setup = runner.prepare(scenario, 3, scenario.output)
    full = Keep(10, layout().width)  # ten rows, then none: the loop must not spin
    with pytest.raises(RuntimeError, match=r"Keep.rows\(\) gave no row to fill"):
        runner.simulate(setup, full)
    assert full.count == 10
