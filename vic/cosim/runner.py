"""Run a scenario: the controller FMU and the PyBullet WAM, coupled step by step (docs/scenarios.md).

Each step: read the plant's joint state, give it to the FMU with the scripted obstacles and
pause flag, read the torque, step the plant with it, then doStep the FMU. The FMU is the
only controller; the runner scripts the world and logs every step. The same scenario gives
the same log.
"""

from __future__ import annotations

import hashlib
import shutil
import time as clock
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

import plant
import vic
from plant.wam import WamPlant
from vic.controller.export import export
from vic.cosim.fmu import ControllerError, FmuController, output_slices
from vic.cosim.script import Script
from vic.learning.fit import FitOptions, fitted_schedule
from vic.learning.schedule import Schedule, load
from vic.logs import topics as T
from vic.logs.recorder import CHUNK, Recorder, row_slices
from vic.model import ik
from vic.model.wam import WamModel, build_model
from vic.scenario import Scenario


@dataclass
class Summary:
    scenario: str
    output: str
    stop_reason: str  # "completed", "interrupted" or the error
    steps: int
    duration: float  # s simulated
    wall_time: float  # s
    real_time_factor: float
    tracking_rms_pos: float  # m
    tracking_max_pos: float  # m
    tracking_rms_ori: float  # rad
    min_clearance: dict = field(default_factory=dict)  # obstacle -> m (distance - radius)
    saturated_steps: int = 0
    phase_end: float = 0.0  # s

    def text(self) -> str:
        lines = [f"scenario        {self.scenario}",
                 f"log             {self.output}",
                 f"stopped         {self.stop_reason}",
                 f"simulated       {self.duration:.3f} s in {self.steps} steps",
                 f"wall time       {self.wall_time:.2f} s (real-time factor {self.real_time_factor:.1f})",
                 f"tracking        position RMS {1e3 * self.tracking_rms_pos:.2f} mm, max "
                 f"{1e3 * self.tracking_max_pos:.2f} mm; orientation RMS "
                 f"{np.degrees(self.tracking_rms_ori):.2f} deg",
                 f"reference phase {self.phase_end:.3f} s at the end"]
        for name, clearance in self.min_clearance.items():
            lines.append(f"obstacle {name:<7} minimum clearance {1e3 * clearance:.1f} mm")
        lines.append(f"saturation      {self.saturated_steps} steps")
        return "\n".join(lines)


def prepare_schedule(scenario: Scenario, out: Path) -> Path:
    """The scenario's schedule: its file, or fitted from its demonstrations (once: the fit
    is cached) and copied to `out`."""
    if scenario.schedule is not None:
        load(scenario.schedule)  # checked, so a bad file fails before the run
        return scenario.schedule
    fitted = fitted_schedule(scenario.demonstrations, FitOptions(period=scenario.period))
    shutil.copyfile(fitted, out)
    return out


def start_configuration(scenario: Scenario, schedule: Schedule, model: WamModel) -> np.ndarray:
    if scenario.start is not None:
        return scenario.start
    q, error = ik.solve(model, schedule.ref_pos[0], schedule.ref_quat[0], plant.READY)
    if error > 1e-6:
        raise RuntimeError(f"{scenario.path}: no joint configuration reaches the reference's "
                           f"first pose (error {error:.2g}); give [robot] start")
    return q


def _plant(scenario: Scenario, q0: np.ndarray, gui: bool) -> WamPlant:
    wam = WamPlant(time_step=scenario.step, gui=gui, joint_damping=scenario.joint_damping, q0=q0)
    for ob in scenario.obstacles:
        wam.add_obstacle(ob.name, ob.centre(0.0), ob.radius)
    for p in scenario.pushes:
        wam.push(p.link, p.force, p.torque, start=p.start, duration=p.duration)
    if scenario.mouth is not None:
        wam.add_head(scenario.mouth)
    if scenario.glass and gui:  # visual only: nobody sees it without the window
        wam.attach_glass()
    return wam


def run(scenario: Scenario, *, fmi: int = 3, output: str | Path | None = None, gui: bool = False,
        progress=None) -> Summary:
    """Run the scenario and write its log; `progress(steps_done)` is called now and then."""
    output = Path(output) if output else scenario.output
    output.parent.mkdir(parents=True, exist_ok=True)
    schedule_path = prepare_schedule(scenario, output.with_suffix(".vics"))
    schedule = load(schedule_path)
    fmu_path = export(schedule_path, output.with_suffix(f".fmi{fmi}.fmu"), fmi)
    model = build_model()
    q0 = start_configuration(scenario, schedule, model)
    n = int(round(scenario.duration / scenario.step))
    script = Script(scenario)
    slices = output_slices()
    tally = _Tally(scenario, script, slices)
    recorder = Recorder(output, {
        "urdf": plant.URDF_PATH.read_text(), "step_ns": int(round(scenario.step * 1e9)),
        "step": scenario.step, "mode": scenario.mode, "slices": slices,
        "links": [j.child for j in model.chain.joints], "link_frames": model.link_frames,
        "obstacles": [(ob.name, ob.radius) for ob in scenario.obstacles], "script": script.steps,
        "pushes": [{"link": p.link, "start": p.start, "duration": p.duration,
                    "force": p.force.tolist(), "torque": p.torque.tolist()}
                   for p in scenario.pushes]},
        n_outputs=slices['alpha'].stop, on_chunk=tally.add)
    controller = wam = None
    saturated_steps, reason = 0, "completed"
    started = clock.perf_counter()
    try:
        controller = FmuController(fmu_path, fmi, {"mode": scenario.mode, **scenario.parameters})
        wam = _plant(scenario, q0, gui)
        controller.input("obstacle.radius")[:] = script.radii
        state_in = controller.joint_state
        ox, oy, oz = (controller.input(f"obstacle.{a}") for a in "xyz")
        outputs, bools = controller.outputs, controller.bools
        tau_out = controller.out("tau")
        n_obs, step, obstacles_every = len(scenario.obstacles), scenario.step, T.OBSTACLES_EVERY
        started = clock.perf_counter()
        for block in range(0, n, CHUNK):  # the script a block of steps at a time
            stop = min(n, block + CHUNK)
            centres, active, paused = script.steps(block, stop)
            # the Boolean inputs (pause, obstacle.active) are sent only at the steps they change
            changed = script.flag_changes(block, stop).tolist()
            pause_flags = paused.tolist()
            for i in range(len(pause_flags)):
                k = block + i
                qdq = wam.state_vector()
                state_in[:] = qdq
                if n_obs:
                    ox[:], oy[:], oz[:] = centres[i, :, 0], centres[i, :, 1], centres[i, :, 2]
                    bools[1:] = active[i]
                bools[0] = pause_flags[i]
                controller.evaluate(changed[i])
                report = wam.step(tau_out)
                controller.do_step(k * step, step)
                sat = controller.saturated or report.any_saturated
                saturated_steps += sat
                row = recorder.row()
                row[:14] = qdq
                row[14:21] = report.applied
                row[21:-2] = outputs
                row[-2], row[-1] = sat, pause_flags[i]
                if n_obs and k % obstacles_every == 0:
                    for j, ob in enumerate(scenario.obstacles):  # the plant's visual spheres
                        wam.move_obstacle(ob.name, centres[i, j])
                recorder.commit()
                if progress is not None and k % 500 == 0:
                    progress(k + 1)
    except KeyboardInterrupt:
        reason = "interrupted"
    except (ControllerError, ValueError, RuntimeError) as exc:
        reason = f"error: {exc}"
    finally:
        if wam is not None:
            wam.close()
        if controller is not None:
            controller.close()
        wall = clock.perf_counter() - started
        recorder.flush()  # the last steps reach the tally too
        summary = tally.summary(output, reason, wall, saturated_steps)
        recorder.close({
            "scenario": scenario.text, "scenario_path": str(scenario.path),
            "vic_version": vic.__version__, "fmi_version": str(fmi),
            "fmu_sha256": hashlib.sha256(fmu_path.read_bytes()).hexdigest(),
            "schedule_sha256": hashlib.sha256(schedule_path.read_bytes()).hexdigest(),
            "stop_reason": reason, "step": repr(scenario.step), "summary": asdict(summary)})
    return summary


class _Tally:
    """The summary's numbers, gathered from the log's rows a chunk at a time as the recorder
    hands them over: a run keeps none of its rows."""

    def __init__(self, scenario: Scenario, script: Script, slices: dict):
        self.scenario, self.script = scenario, script
        self.sl = row_slices(slices)
        self.steps, self.sq_pos, self.sq_ori, self.max_pos, self.phase = 0, 0.0, 0.0, 0.0, 0.0
        self.clearance: dict[str, float] = {}

    def add(self, start: int, rows: np.ndarray) -> None:
        sl = self.sl
        ee = rows[:, sl["ee_pos"]]
        err = np.linalg.norm(ee - rows[:, sl["ref_pos"]], axis=1)
        dots = np.abs(np.sum(rows[:, sl["ee_quat"]] * rows[:, sl["ref_quat"]], axis=1))
        self.sq_pos += float(np.sum(err**2))
        self.sq_ori += float(np.sum((2 * np.arccos(np.minimum(dots, 1.0)))**2))
        self.max_pos = max(self.max_pos, float(err.max()))
        if self.scenario.obstacles:
            centres, active, _ = self.script.steps(start, start + len(rows))
            for i, ob in enumerate(self.scenario.obstacles):
                mask = active[:, i]
                if mask.any():
                    d = float(np.min(np.linalg.norm(ee[mask] - centres[mask, i], axis=1))) - ob.radius
                    self.clearance[ob.name] = min(self.clearance.get(ob.name, np.inf), d)
        self.steps += len(rows)
        self.phase = float(rows[-1, sl["phase"].start])

    def summary(self, output: Path, reason: str, wall: float, saturated_steps: int) -> Summary:
        scenario, n = self.scenario, max(self.steps, 1)
        duration = self.steps * scenario.step
        return Summary(
            scenario=str(scenario.path), output=str(output), stop_reason=reason,
            steps=self.steps, duration=duration, wall_time=wall,
            real_time_factor=duration / wall if wall > 0 else 0.0,
            tracking_rms_pos=float(np.sqrt(self.sq_pos / n)), tracking_max_pos=self.max_pos,
            tracking_rms_ori=float(np.sqrt(self.sq_ori / n)),
            min_clearance={ob.name: self.clearance[ob.name] for ob in scenario.obstacles
                           if ob.name in self.clearance},
            saturated_steps=int(saturated_steps), phase_end=self.phase)
