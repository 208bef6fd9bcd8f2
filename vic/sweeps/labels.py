"""What a sweep's keys and metrics are, for its figures' axes: a name, a unit and the factor
from vic's SI values to that unit ("ball, y (mm)": metres shown as millimetres). Declared once
here for the scenario's keys and the summary's metrics; an FMU parameter's name and unit come
from the controller's contract, a signal's unit from the row field it reads."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from vic.controller import contract
from vic.keys import tokens
from vic.scenario import Scenario
from vic.sweeps.metrics import SignalMetric


@dataclass(frozen=True)
class Label:
    name: str
    unit: str = ""
    scale: float = 1.0  # shown = scale * value

    @property
    def text(self) -> str:
        return f"{self.name} ({self.unit})" if self.unit else self.name


MM = ("mm", 1e3)  # lengths: metres shown as millimetres
_UNITS = {"m": MM, "rad": ("deg", 180 / math.pi), "m/s": ("mm/s", 1e3)}
# scenario keys (by their key path's names, indices dropped) that are not FMU parameters
_KEYS = {"duration": ("duration", "s"), "step": ("step", "s"),
         "robot.joint_damping": ("joint damping", "N m s/rad"),
         "controller.period": ("schedule sample time", "s"),
         "pushes.start": ("push start", "s"), "pushes.duration": ("push duration", "s")}
_SUMMARY = {"tracking_rms_pos": ("position tracking error, RMS", "m"),
            "tracking_max_pos": ("position tracking error, max", "m"),
            "tracking_rms_ori": ("orientation tracking error, RMS", "rad"),
            "saturated_steps": ("steps at a torque limit", ""),
            "phase_end": ("reference phase at the end", "s"), "steps": ("steps", ""),
            "stiffness_energy": ("energy the varying K_P put in", "J"),
            "drinking_error_mean": ("glass to mouth while drinking, mean", "m"),
            "drinking_error_max": ("glass to mouth while drinking, max", "m"),
            "drinking_stiffness": ("drinking position stiffness, smallest eigenvalue", "N/m")}
_PER_OBSTACLE = {"clearance": ("TCP clearance", "m"), "arm_clearance": ("whole-arm clearance", "m"),
                 "contact_force": ("peak contact force", "N")}
_ROW = {"q": "rad", "dq": "rad/s", "applied": "N m"}  # the row's fields before the outputs


def _label(name: str, unit: str) -> Label:
    shown, scale = _UNITS.get(unit, (unit, 1.0))
    return Label(name, shown, scale)


def key_label(key: str, scenario: Scenario) -> Label:
    """The label of scenario key path `key` (a sweep axis), `scenario` its base."""
    path = tokens(key)
    names = ".".join(t for t in path if isinstance(t, str))
    axis = "xyz"[path[-1]] if path and isinstance(path[-1], int) and path[-1] < 3 else ""
    if names in ("obstacles.position", "obstacles.radius", "obstacles.velocity") and \
            isinstance(path[1], int) and path[1] < len(scenario.obstacles):
        what = scenario.obstacles[path[1]].name
        if names == "obstacles.position":
            return _label(f"obstacle {what}, {axis}", "m")
        if names == "obstacles.velocity":
            return _label(f"obstacle {what}'s velocity, {axis}", "m/s")
        return _label(f"obstacle {what}'s radius", "m")
    if names == "scene.mouth":
        return _label(f"mouth, {axis}", "m")
    if names == "pushes.force":
        return _label(f"push force, {axis}", "N")
    if names == "pushes.torque":
        return _label(f"push torque, {axis}", "N m")
    if names in _KEYS:
        return _label(*_KEYS[names])
    if names.startswith("controller."):
        parameter = names.split(".", 1)[1]
        for var in contract.variables():
            if var.name == parameter:
                return _label(parameter, var.unit.replace(".", " "))
    return Label(key)


def metric_label(name: str, signals: tuple[SignalMetric, ...] = ()) -> Label:
    """The label of a sweep metric: a summary field, a per-obstacle one or a signal's."""
    if name in _SUMMARY:
        return _label(*_SUMMARY[name])
    m = re.fullmatch(r"(clearance|arm_clearance|contact_force)\.(.+)", name)
    if m:
        what, unit = _PER_OBSTACLE[m.group(1)]
        return _label(f"{what}, {m.group(2)}", unit)
    for s in signals:
        if s.name == name:
            return _label(f"{name}: {s.stat} of {s.text}", _signal_unit(s))
    return Label(name)


def _signal_unit(s: SignalMetric) -> str:
    """The unit of the row field a signal reads (the contract's, for the FMU's outputs)."""
    field = s.signal.fields[0]
    units = {**{v.name: v.unit.replace(".", " ") for v in contract.variables()}, **_ROW}
    return units.get(field, "")
