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
from vic.controller.law import N_OBSTACLES
from vic.cosim.fmu import ControllerError, FmuController, output_slices
from vic.learning.fit import FitOptions, fitted_schedule
from vic.learning.schedule import Schedule, load
from vic.logs import topics as T
from vic.logs.recorder import OUT, Recorder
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


def _script(scenario: Scenario, n: int):
    """Obstacle centres (n, N, 3), active flags (n, N) and pause flags (n,) per step."""
    t = np.arange(n) * scenario.step
    centres = np.zeros((n, N_OBSTACLES, 3))
    active = np.zeros((n, N_OBSTACLES), bool)
    radii = np.full(N_OBSTACLES, 0.05)
    for k, ob in enumerate(scenario.obstacles):
        for axis in range(3):
            centres[:, k, axis] = np.interp(t, ob.waypoints[:, 0], ob.waypoints[:, axis + 1])
        active[:, k] = (t >= ob.appear) & (t < ob.disappear)
        radii[k] = ob.radius
    paused = np.zeros(n, bool)
    for p in scenario.pauses:
        paused |= (t >= p.start) & (t < p.start + p.duration)
    return centres, active, radii, paused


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
    step_ns = int(round(scenario.step * 1e9))
    centres, active, radii, paused = _script(scenario, n)

    links = [j.child for j in model.chain.joints]  # the /tf frames
    slices = output_slices()
    recorder = Recorder(output, {
        "urdf": plant.URDF_PATH.read_text(), "step_ns": step_ns, "step": scenario.step,
        "mode": scenario.mode, "links": links, "link_frames": model.link_frames,
        "slices": slices,
        "obstacles": [(ob.name, ob.radius) for ob in scenario.obstacles],
        "centres": centres, "active": active,
        "pushes": [{"link": p.link, "start": p.start, "duration": p.duration,
                    "force": p.force.tolist(), "torque": p.torque.tolist()}
                   for p in scenario.pushes]},
        n_outputs=slices['alpha'].stop)
    controller = wam = None
    saturated_steps, steps, reason = 0, 0, "completed"
    started = clock.perf_counter()
    try:
        controller = FmuController(fmu_path, fmi, {"mode": scenario.mode, **scenario.parameters})
        wam = _plant(scenario, q0, gui)
        controller.input("obstacle.radius")[:] = radii
        state_in = controller.joint_state
        ox, oy, oz = (controller.input(f"obstacle.{a}") for a in "xyz")
        outputs, bools = controller.outputs, controller.bools
        tau_out = controller.out("tau")
        n_obs = len(scenario.obstacles)
        step, pause_flags = scenario.step, paused.tolist()
        # the Boolean inputs (pause, obstacle.active) are sent only at the steps they change
        flags = np.column_stack([paused, active])
        changed = np.ones(n, bool)
        changed[1:] = np.any(flags[1:] != flags[:-1], axis=1)
        changed = changed.tolist()
        obstacles_every = T.OBSTACLES_EVERY
        started = clock.perf_counter()
        for k in range(n):
            qdq = wam.state_vector()
            state_in[:] = qdq
            if n_obs:
                ox[:], oy[:], oz[:] = centres[k, :, 0], centres[k, :, 1], centres[k, :, 2]
                bools[1:] = active[k]
            bools[0] = pause_flags[k]
            controller.evaluate(changed[k])
            report = wam.step(tau_out)
            controller.do_step(k * step, step)
            sat = controller.saturated or report.any_saturated
            saturated_steps += sat
            row = recorder.row()
            row[:14] = qdq
            row[14:21] = report.applied
            row[21:-2] = outputs
            row[-2], row[-1] = sat, pause_flags[k]
            if n_obs and k % obstacles_every == 0:
                for i, ob in enumerate(scenario.obstacles):  # the plant's visual spheres
                    wam.move_obstacle(ob.name, centres[k, i])
            recorder.commit()
            steps = k + 1
            if progress is not None and k % 500 == 0:
                progress(steps)
    except KeyboardInterrupt:
        reason = "interrupted"
    except (ControllerError, ValueError, RuntimeError) as exc:
        reason = f"error: {exc}"
    finally:
        if wam is not None:
            wam.close()
        if controller is not None:
            controller.close()
        rows = recorder.rows_done()
        wall = clock.perf_counter() - started
        summary = _summarise(scenario, output, reason, steps, wall, rows, slices,
                             centres[:steps], active[:steps], saturated_steps)
        recorder.close({
            "scenario": scenario.text, "scenario_path": str(scenario.path),
            "vic_version": vic.__version__, "fmi_version": str(fmi),
            "fmu_sha256": hashlib.sha256(fmu_path.read_bytes()).hexdigest(),
            "schedule_sha256": hashlib.sha256(schedule_path.read_bytes()).hexdigest(),
            "stop_reason": reason, "step": repr(scenario.step), "summary": asdict(summary)})
    return summary


def _summarise(scenario, output, reason, steps, wall, rows, slices, centres, active,
               saturated_steps) -> Summary:
    out = rows[:, OUT:]
    ee, ref = out[:, slices["ee_pos"]], out[:, slices["ref_pos"]]
    dots = np.abs(np.sum(out[:, slices["ee_quat"]] * out[:, slices["ref_quat"]], axis=1))
    ori_err = 2 * np.arccos(np.minimum(dots, 1.0))
    err = np.linalg.norm(ee - ref, axis=1) if steps else np.zeros(1)
    clearance = {}
    for i, ob in enumerate(scenario.obstacles):
        mask = active[:, i]
        if mask.any():
            d = np.linalg.norm(ee[mask] - centres[mask, i], axis=1) - ob.radius
            clearance[ob.name] = float(d.min())
    duration = steps * scenario.step
    return Summary(
        scenario=str(scenario.path), output=str(output), stop_reason=reason, steps=steps,
        duration=duration, wall_time=wall, real_time_factor=duration / wall if wall > 0 else 0.0,
        tracking_rms_pos=float(np.sqrt(np.mean(err**2))), tracking_max_pos=float(err.max()),
        tracking_rms_ori=float(np.sqrt(np.mean(ori_err**2))) if steps else 0.0,
        min_clearance=clearance, saturated_steps=int(saturated_steps),
        phase_end=float(out[-1, slices["phase"]][0]) if steps else 0.0)
