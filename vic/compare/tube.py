"""Tube comparison of a candidate run against a baseline (docs/compare.md).

For a baseline signal b(t), the tube has half-width w(t) = max(abs, rel |b(t)|) in value and
is widened by `time` in time: upper(t) = max of b + w over [t - time, t + time], lower(t) the
min of b - w over the same window (as csv-compare and funnel do). The candidate, linearly
resampled onto the baseline's time stamps over the common time span, passes where
lower <= c <= upper. The abs floor keeps signals near zero from failing on rounding.
"""

from __future__ import annotations

import fnmatch
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from vic import numbers
from vic.compare.signals import Group, groups
from vic.errors import InputError
from vic.logs.reader import Run

DEFAULTS = {"abs": 1e-6, "rel": 1e-3, "time": 0.002}
RANGES = {"abs": numbers.Range(0), "rel": numbers.Range(0),
          "time": numbers.Range(0, 10.0)}  # s: the window the tube is widened over


class CompareError(InputError):
    """Inputs that cannot be compared (exit 2)."""


@dataclass(frozen=True)
class Tolerance:
    abs: float
    rel: float
    time: float


@dataclass
class Tolerances:
    default: Tolerance = field(default_factory=lambda: Tolerance(**DEFAULTS))
    overrides: list[tuple[str, Tolerance]] = field(default_factory=list)  # (glob, tolerance)

    def of(self, name: str) -> Tolerance:
        """The tolerance of a signal: the last override whose pattern matches, else default."""
        for pattern, tol in reversed(self.overrides):
            if fnmatch.fnmatchcase(name, pattern):
                return tol
        return self.default


def load_tolerances(path: str | Path) -> Tolerances:
    """A TOML file: [default] abs, rel, time; [[signals]] match = "glob", abs, rel, time."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise CompareError(f"{path}: cannot read tolerances: {exc}") from None

    def tolerance(table: dict, where: str, base: dict) -> Tolerance:
        unknown = set(table) - {"abs", "rel", "time", "match"}
        if unknown:
            raise CompareError(f"{path}: {where}.{sorted(unknown)[0]}: unknown key "
                             "(abs, rel, time, match)")
        values = dict(base)
        for key in ("abs", "rel", "time"):
            if key in table:
                why = RANGES[key].why(table[key])
                if why:
                    raise CompareError(f"{path}: {where}.{key}: {why}")
                values[key] = float(table[key])
        return Tolerance(**values)

    unknown = set(data) - {"default", "signals"}
    if unknown:
        raise CompareError(f"{path}: {sorted(unknown)[0]}: unknown key (default, signals)")
    if not isinstance(data.get("default", {}), dict):
        raise CompareError(f"{path}: default: expected a table ([default])")
    if not isinstance(data.get("signals", []), list):
        raise CompareError(f"{path}: signals: expected an array of tables ([[signals]])")
    default = tolerance(data.get("default", {}), "default", DEFAULTS)
    base = {"abs": default.abs, "rel": default.rel, "time": default.time}
    overrides = []
    for k, table in enumerate(data.get("signals", [])):
        if not isinstance(table, dict) or not isinstance(table.get("match"), str):
            raise CompareError(f"{path}: signals[{k}]: needs match = \"glob\"")
        overrides.append((table["match"], tolerance(table, f"signals[{k}]", base)))
    return Tolerances(default, overrides)


@dataclass
class Verdict:
    signal: str
    passed: bool
    max_error: float  # largest |candidate - baseline| over the common span
    max_error_time: float  # s
    violation: float  # how far outside the tube at worst (0 when it passes)
    violation_time: float | None
    tolerance: Tolerance


@dataclass
class Result:
    verdicts: list[Verdict]
    baseline_span: tuple[float, float]
    candidate_span: tuple[float, float]
    notes: list[str] = field(default_factory=list)  # length mismatches and the like

    @property
    def passed(self) -> bool:
        return all(v.passed for v in self.verdicts) and not self.length_mismatch

    @property
    def length_mismatch(self) -> bool:
        return bool(self.notes)

    @property
    def failures(self) -> list[Verdict]:
        return [v for v in self.verdicts if not v.passed]


def _resample(t_from: np.ndarray, values: np.ndarray, t_to: np.ndarray) -> np.ndarray:
    """Linear interpolation of every column of values (n, k) at t_to (m,)."""
    idx = np.clip(np.searchsorted(t_from, t_to, side="right") - 1, 0, max(len(t_from) - 2, 0))
    if len(t_from) < 2:
        return np.repeat(values[:1], len(t_to), axis=0)
    span = t_from[idx + 1] - t_from[idx]
    w = np.clip((t_to - t_from[idx]) / np.where(span > 0, span, 1), 0, 1)[:, None]
    return values[idx] * (1 - w) + values[idx + 1] * w


def _widen(t, upper, lower, tau, dt):
    """The tube's bounds over [t - tau, t + tau]: the piecewise-linear baseline's extremes lie at
    the samples inside the window or at its two ends."""
    if tau <= 0 or dt <= 0:
        return upper, lower
    inside = int(tau / dt + 1e-9)
    if inside > 0:
        upper_w = maximum_filter1d(upper, 2 * inside + 1, mode="nearest")
        lower_w = minimum_filter1d(lower, 2 * inside + 1, mode="nearest")
    else:
        upper_w, lower_w = upper, lower
    for shift in (-tau, tau):
        upper_w = np.maximum(upper_w, np.interp(t + shift, t, upper))
        lower_w = np.minimum(lower_w, np.interp(t + shift, t, lower))
    return upper_w, lower_w


def _compare_group(base: Group, cand: Group, tols: list[Tolerance]) -> list[Verdict]:
    abs_tol = np.array([x.abs for x in tols])
    rel_tol = np.array([x.rel for x in tols])
    width = np.maximum(abs_tol, rel_tol * np.abs(base.values))
    upper, lower = base.values + width, base.values - width
    dt = float(np.median(np.diff(base.t))) if len(base.t) > 1 else 0.0
    # the tube is built on the whole baseline, then read where both runs have samples
    lo, hi = max(base.t[0], cand.t[0]), min(base.t[-1], cand.t[-1])
    keep = (base.t >= lo - 1e-12) & (base.t <= hi + 1e-12)
    t, b = base.t[keep], base.values[keep]
    c = _resample(cand.t, cand.values, t)
    verdicts = []
    for j, name in enumerate(base.names):
        up, low = _widen(base.t, upper[:, j], lower[:, j], tols[j].time, dt)
        outside = np.maximum(c[:, j] - up[keep], low[keep] - c[:, j])
        error = np.abs(c[:, j] - b[:, j])
        k_err = int(np.argmax(error)) if len(error) else 0
        k_out = int(np.argmax(outside)) if len(outside) else 0
        failed = bool(len(outside) and outside[k_out] > 0)
        verdicts.append(Verdict(
            signal=name, passed=not failed,
            max_error=float(error[k_err]) if len(error) else 0.0,
            max_error_time=float(t[k_err]) if len(t) else 0.0,
            violation=float(outside[k_out]) if failed else 0.0,
            violation_time=float(t[k_out]) if failed else None, tolerance=tols[j]))
    return verdicts


def compare(baseline: Run, candidate: Run, tolerances: Tolerances = Tolerances(),
            patterns: list[str] | None = None) -> Result:
    """Compare every (selected) signal of the baseline with the candidate's."""
    base = {g.topic: g for g in groups(baseline)}
    cand = {g.topic: g for g in groups(candidate)}
    missing = sorted(set(base) ^ set(cand))
    if missing:
        side = "candidate" if missing[0] in base else "baseline"
        raise CompareError(f"topic {missing[0]} is missing in the {side}")
    verdicts = []
    for topic, b in base.items():
        c = cand[topic]
        if set(b.names) != set(c.names):
            extra = sorted(set(b.names) ^ set(c.names))
            raise CompareError(f"signal {extra[0]} is in only one of the logs")
        chosen = [j for j, n in enumerate(b.names)
                  if not patterns or any(fnmatch.fnmatchcase(n, p) for p in patterns)]
        if not chosen:
            continue
        names = [b.names[j] for j in chosen]
        column = {n: j for j, n in enumerate(c.names)}  # signals are matched by name
        b_sel = Group(topic, b.t, names, b.values[:, chosen])
        c_sel = Group(topic, c.t, names, c.values[:, [column[n] for n in names]])
        verdicts += _compare_group(b_sel, c_sel, [tolerances.of(n) for n in b_sel.names])
    if patterns and not verdicts:
        raise CompareError(f"no signal matches {', '.join(patterns)}")
    span = lambda run: (float(run.t[0]), float(run.t[-1])) if len(run.t) else (0.0, 0.0)  # noqa: E731
    result = Result(verdicts, span(baseline), span(candidate))
    b_span, c_span = result.baseline_span, result.candidate_span
    slack = tolerances.default.time + 1e-9
    if abs(b_span[1] - c_span[1]) > slack or abs(b_span[0] - c_span[0]) > slack:
        result.notes.append(f"different lengths: the baseline spans {b_span[0]:g}..{b_span[1]:g} s, "
                            f"the candidate {c_span[0]:g}..{c_span[1]:g} s; compared over the "
                            "common span")
    return result
