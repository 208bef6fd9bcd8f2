"""What a sweep measures in each run: fields of the run's summary (vic.cosim.summary) and
statistics of logged signals over a time window, gathered a chunk of rows at a time.

A signal is a field of the row (vic.cosim.row: q, dq, applied, every Float64 output of the
FMU, saturated, paused): `phase`, a component `force[2]`, a norm `|force|` or the norm of
a difference `|ee_pos - ref_pos|`. Row k is the step at time k * step.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from vic.controller.contract import N_JOINTS
from vic.cosim.row import RowLayout, layout
from vic.cosim.summary import Summary
from vic.scenario import Scenario

PER_OBSTACLE = ("min_clearance", "min_arm_clearance", "peak_contact_force")  # summary dicts
SUMMARY = ("tracking_rms_pos", "tracking_max_pos", "tracking_rms_ori", "saturated_steps",
           "phase_end", "steps", "stiffness_energy", "drinking_error_mean", "drinking_error_max",
           "drinking_stiffness")
_FIELD = r"([a-z_]+)"
_FORMS = ((re.compile(rf"^{_FIELD}$"), "field"), (re.compile(rf"^{_FIELD}\[(\d+)\]$"), "item"),
          (re.compile(rf"^\|\s*{_FIELD}\s*\|$"), "norm"),
          (re.compile(rf"^\|\s*{_FIELD}\s*-\s*{_FIELD}\s*\|$"), "distance"))


def summary_metric(name: str) -> str | None:
    """The summary field a metric name reads ('clearance.ball' -> min_clearance, the TCP's;
    'arm_clearance.ball' -> min_arm_clearance, the whole arm's; 'contact_force.ball' ->
    peak_contact_force, N), or None."""
    if name in SUMMARY:
        return name
    if re.fullmatch(r"clearance\.[\w-]+", name):
        return "min_clearance"
    if re.fullmatch(r"arm_clearance\.[\w-]+", name):
        return "min_arm_clearance"
    if re.fullmatch(r"contact_force\.[\w-]+", name):
        return "peak_contact_force"
    return None


@dataclass(frozen=True)
class Signal:
    form: str  # "field", "item", "norm" or "distance"
    fields: tuple  # row field names
    index: int = 0

    def values(self, rows: np.ndarray, row: RowLayout) -> np.ndarray:
        """(n,) values of the signal in rows (n, width) of layout `row`."""
        first = rows[:, row[self.fields[0]]]
        if self.form == "field":
            return first[:, 0]
        if self.form == "item":
            return first[:, self.index]
        if self.form == "norm":
            return np.linalg.norm(first, axis=1)
        return np.linalg.norm(first - rows[:, row[self.fields[1]]], axis=1)


def parse_signal(text: str, n_joints: int = N_JOINTS) -> tuple[Signal | None, str]:
    """A signal from its text (the row of a robot of n_joints), or None and why it is not
    one."""
    fields = layout(n_joints).slices
    known = f"row fields: {', '.join(fields)}"
    for pattern, form in _FORMS:
        m = pattern.match(text.strip())
        if not m:
            continue
        names = [g for g in m.groups() if not g.isdigit()]
        for name in names:
            if name not in fields:
                return None, f"unknown signal {name!r} ({known})"
        size = [fields[n].stop - fields[n].start for n in names]
        if form == "field" and size[0] > 1:
            return None, (f"{names[0]} has {size[0]} components: give one ({names[0]}[0]) or "
                          f"the norm (|{names[0]}|)")
        if form == "item" and int(m.group(2)) >= size[0]:
            return None, f"{names[0]} has {size[0]} components, no [{m.group(2)}]"
        if form == "distance" and size[0] != size[1]:
            return None, f"{names[0]} and {names[1]} differ in size ({size[0]}, {size[1]})"
        index = int(m.group(2)) if form == "item" else 0
        return Signal(form, tuple(names), index), ""
    return None, (f"cannot read {text!r}: expected FIELD, FIELD[i], |FIELD| or "
                  f"|FIELD - FIELD| ({known})")


@dataclass(frozen=True)
class SignalMetric:
    STATS = ("max", "min", "mean", "rms")

    name: str
    text: str
    signal: Signal
    stat: str
    start: float  # s
    end: float  # s, inf: to the end


@dataclass(frozen=True)
class Metrics:
    summary: tuple[str, ...]  # summary metric names
    signals: tuple[SignalMetric, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return self.summary + tuple(s.name for s in self.signals)

    def missing(self, scenario: Scenario) -> str:
        """Why a metric cannot be measured in the scenario, or ""."""
        obstacles = {ob.name for ob in scenario.obstacles}
        for name in self.summary:
            if summary_metric(name) in PER_OBSTACLE \
                    and name.split(".", 1)[1] not in obstacles:
                return (f"{name}: the scenario has no obstacle {name.split('.', 1)[1]!r} "
                        f"(obstacles: {', '.join(sorted(obstacles)) or 'none'})")
        drinking = [name for name in self.summary if name.startswith("drinking_")]
        if drinking and scenario.mouth is None:
            return f"{drinking[0]}: the scenario has no [scene] mouth to drink at"
        for s in self.signals:
            if s.start >= scenario.duration:
                return f"signals.{s.name}: from = {s.start:g} s is not before the run's end"
        return ""


class Accumulator:
    """The signal statistics of a run, from its rows a chunk at a time."""

    def __init__(self, metrics: Metrics, step: float, row: RowLayout):
        self.metrics, self.step, self.row = metrics, step, row
        n = len(metrics.signals)
        self.count = np.zeros(n, int)
        self.sum, self.sq = np.zeros(n), np.zeros(n)
        self.max, self.min = np.full(n, -np.inf), np.full(n, np.inf)

    def add(self, start: int, rows: np.ndarray) -> None:
        t = (start + np.arange(len(rows))) * self.step
        for k, s in enumerate(self.metrics.signals):
            inside = (t >= s.start - 1e-12) & (t <= s.end + 1e-12)
            if not inside.any():
                continue
            v = s.signal.values(rows[inside], self.row)
            self.count[k] += len(v)
            self.sum[k] += float(np.sum(v))
            self.sq[k] += float(np.sum(v * v))
            self.max[k] = max(self.max[k], float(v.max()))
            self.min[k] = min(self.min[k], float(v.min()))

    def values(self) -> dict[str, float]:
        out = {}
        for k, s in enumerate(self.metrics.signals):
            n = self.count[k]
            out[s.name] = (math.nan if not n else
                           {"max": self.max[k], "min": self.min[k], "mean": self.sum[k] / n,
                            "rms": math.sqrt(self.sq[k] / n)}[s.stat])
        return {k: float(v) for k, v in out.items()}


def measure(metrics: Metrics, summary: Summary, signals: Accumulator) -> dict[str, float]:
    """Every metric of a finished (or stopped) run; NaN where the run gave none."""
    out = {}
    for name in metrics.summary:
        field = summary_metric(name)
        if field in PER_OBSTACLE:
            out[name] = float(getattr(summary, field).get(name.split(".", 1)[1], math.nan))
        else:
            value = getattr(summary, name)
            out[name] = math.nan if value is None else value if isinstance(value, int) \
                else float(value)
    out.update(signals.values())
    return out
