"""Sweep files: a base scenario, axes over its keys, how they combine, the metrics of each run
and what makes a run pass (docs/sweeps.md).

Every problem is a SweepError naming the file, the key path and, where it can be found, the
line; a point whose scenario cannot be run is refused before any run starts.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import tomli_w

from vic import numbers, resources
from vic.controller.export import sources_digest
from vic.errors import InputError
from vic.keys import assign, tokens
from vic.scenario import Checker, Scenario, ScenarioError, find, find_file, parse, read_toml
from vic.sweeps.metrics import SUMMARY, Metrics, SignalMetric, parse_signal, summary_metric


class SweepError(InputError):
    """A sweep file that cannot be run."""


class _Checker(Checker):
    error = SweepError


TOP = {"name", "description", "base", "fmi", "set", "axes", "combine", "samples", "seed",
       "metrics", "signals", "pass", "plot", "plant"}
AXIS = {"key", "values", "linspace", "uniform", "normal", "integers", "count", "seed", "with"}
SIGNAL = {"signal", "stat", "from", "to"}
PLOT = {"metrics", "x", "y"}
COUNT = numbers.Range(1, numbers.MAX_POINTS, integer=True)  # an axis's or a sweep's points
INT64 = numbers.Range(-2**63, 2**63 - 1, integer=True)  # an integers axis's bounds (numpy's)
COMBINE = ("grid", "zip", "random")
DISTRIBUTIONS = ("uniform", "normal", "integers")
FILE_KEYS = (("controller", "schedule"), ("controller", "demonstrations"))
CRITERION = re.compile(r"^\s*([\w.\[\]-]+)\s*(>=|<=|==|!=|>|<)\s*(\S+)\s*$")
OPERATORS = {">=": np.greater_equal, "<=": np.less_equal, "==": np.equal, "!=": np.not_equal,
             ">": np.greater, "<": np.less}


@dataclass(frozen=True)
class Axis:
    key: str  # its key path in the scenario, also its column
    values: tuple | None  # one per point of the axis; None: drawn per sample (combine = random)
    distribution: tuple | None  # ("uniform", low, high), ("normal", mean, std), ("integers", low, high)
    linked: dict  # key path -> values, set together with this axis, one per value


@dataclass(frozen=True)
class Criterion:
    metric: str
    operator: str
    value: float

    def holds(self, value: float) -> bool:
        return bool(OPERATORS[self.operator](value, self.value))

    def __str__(self) -> str:
        return f"{self.metric} {self.operator} {self.value:g}"


@dataclass(frozen=True)
class Point:
    index: int
    id: str  # a hash of the point's full scenario and of the controller's C sources
    values: dict  # column (key path) -> value
    scenario: Scenario


@dataclass(frozen=True)
class Sweep:
    path: Path
    name: str
    description: str
    base: Path
    fmi: int
    axes: tuple[Axis, ...]
    combine: str
    samples: int
    seed: int
    metrics: Metrics
    criteria: tuple[Criterion, ...]
    plot_metrics: tuple[str, ...]
    plot_axes: tuple[str, ...]  # x (and y) of the figures: axis keys
    points: Points

    @property
    def columns(self) -> list[str]:
        """The table's value columns: each axis's key, then the keys linked to it."""
        return [k for axis in self.axes for k in (axis.key, *axis.linked)]


def _plain(value):
    """numpy scalars to the Python values TOML writes."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def _absolute_files(data: dict, folder: Path) -> None:
    for table, key in FILE_KEYS:
        value = data.get(table, {}).get(key)
        if isinstance(value, str):
            data[table][key] = str((folder / value).resolve())


def find_sweep(name_or_path: str | Path) -> Path:
    """The file of a sweep given by path or by the name of a shipped one."""
    return find_file(name_or_path, resources.shipped_sweeps(), SweepError, "sweep")


def load(name_or_path: str | Path) -> Sweep:
    """Read and check a sweep file and every scenario it makes."""
    path = find_sweep(name_or_path)
    text, data = read_toml(path, SweepError)
    c = _Checker(path, text)
    c.table(data, (), TOP)
    name = c.string(data, ("name",), path.stem)
    base_name = c.string(data, ("base",))
    candidate = path.parent / base_name
    try:
        base = find(candidate if candidate.exists() else base_name)
        base_text, base_data = read_toml(base, ScenarioError)
        n_joints = len(parse(base_text, base_data, base).robot.joint_names)
    except ScenarioError as exc:
        c.fail(("base",), f"the base scenario cannot be used: {exc}")
    _absolute_files(base_data, base.parent)
    base_data.pop("output", None)  # the sweep decides where logs go

    plant = c.table(data.get("plant", {}), ("plant",), {"kind"})
    if "kind" in plant:  # [plant] kind: every point's plant (checked with each scenario)
        assign(base_data, "plant.kind", plant["kind"])
    fixed = c.table(data.get("set", {}), ("set",), data.get("set", {}))
    for key, value in _flat(fixed).items():
        why = assign(base_data, key, value)
        if why:
            c.fail(("set", key), why)
    combine = c.string(data, ("combine",), "grid")
    if combine not in COMBINE:
        c.fail(("combine",), f"must be one of {', '.join(COMBINE)}, got {combine!r}")
    seed = c.integer(data, ("seed",), 0, allowed=numbers.SEED)
    axes_data = data.get("axes", [])
    if not isinstance(axes_data, list) or not axes_data \
            or any(not isinstance(a, dict) for a in axes_data):
        c.fail(("axes",), "expected at least one axis ([[axes]] with a key)")
    axes = tuple(_axis(c, a, ("axes", k), combine, seed + k) for k, a in enumerate(axes_data))
    keys = [k for axis in axes for k in (axis.key, *axis.linked)]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        c.fail(("axes",), f"{dup!r} is set by two axes")
    if combine == "zip" and len({len(a.values) for a in axes}) > 1:
        c.fail(("axes",), "combine = 'zip' needs axes of one length, got "
               + ", ".join(str(len(a.values)) for a in axes))
    samples = 0
    if combine == "random":
        if "samples" not in data:
            c.fail(("samples",), "combine = 'random' needs samples >= 1")
        samples = c.integer(data, ("samples",), None, allowed=COUNT)
    elif "samples" in data:
        c.fail(("samples",), "only with combine = 'random'")
    count = _count(axes, combine, samples)
    if count > numbers.MAX_POINTS:
        sizes = " x ".join(str(len(a.values)) for a in axes) if combine == "grid" else ""
        c.fail(("axes",) if combine != "random" else ("samples",),
               f"{count} points{f' ({sizes})' if sizes else ''}: a sweep has at most "
               f"{numbers.MAX_POINTS}")

    for k, axis in enumerate(axes):  # each axis alone on the base: a bad key is named here
        trial = copy.deepcopy(base_data)
        first = _first(axis)
        for key, value in first.items():
            why = assign(trial, key, value)
            if why:
                c.fail(("axes", k, "key") if key == axis.key else ("axes", k, "with", key), why)
        try:
            parse(tomli_w.dumps(trial), trial, path.parent / f"{name}.toml")
        except ScenarioError as exc:
            c.fail(("axes", k), f"{axis.key} = {_show(first[axis.key])}: the scenario cannot be "
                   f"run: {_tail(exc)}")

    criteria = [_criterion(c, rule) for rule in _list(c, data, "pass")]
    metrics = _metrics(c, data, [rule.metric for rule in criteria], n_joints)
    for rule in criteria:
        if rule.metric not in metrics.names:
            c.fail(("pass",), f"{rule.metric!r} is not a metric of this sweep (metrics: "
                   f"{', '.join(metrics.names)})")
    plot = c.table(data.get("plot", {}), ("plot",), PLOT)
    plot_metrics = tuple(_list(c, plot, "metrics", ("plot", "metrics"))) or metrics.names
    for m in plot_metrics:
        if m not in metrics.names:
            c.fail(("plot", "metrics"), f"{m!r} is not a metric of this sweep")
    plot_axes = tuple(c.string(plot, ("plot", a), axes[i].key)
                      for i, a in enumerate(("x", "y")[:min(2, len(axes))]))
    for a, key in zip(("x", "y"), plot_axes):
        if key not in keys:
            c.fail(("plot", a), f"{key!r} is not a column of this sweep ({', '.join(keys)})")
    fmi = c.integer(data, ("fmi",), 3, choices=(2, 3))

    points = Points(c, axes, combine, seed, base_data, name, metrics, count)
    return Sweep(path=path, name=name, description=c.string(data, ("description",), ""),
                 base=base, fmi=fmi, axes=axes, combine=combine, samples=samples, seed=seed,
                 metrics=metrics, criteria=tuple(criteria), plot_metrics=tuple(plot_metrics),
                 plot_axes=plot_axes, points=points)


def _criterion(c: _Checker, rule) -> Criterion:
    m = CRITERION.match(rule) if isinstance(rule, str) else None
    if not m:
        c.fail(("pass",), f"expected rules like 'clearance.ball >= 0.005', got {rule!r}")
    try:
        value = numbers.read(m.group(3), numbers.FINITE)
    except ValueError as exc:
        c.fail(("pass",), f"{rule!r}: {exc}")
    return Criterion(m.group(1), m.group(2), value)


def _flat(table: dict, prefix: str = "") -> dict:
    """[set] as key paths: a table (`controller.k_avoid = 3`, `scene = { mouth = [...] }`)
    merges into the base's table, key by key; any other value replaces the base's."""
    out = {}
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        out.update(_flat(value, path) if isinstance(value, dict) else {path: value})
    return out


def _list(c: _Checker, data: dict, key: str, keys: tuple | None = None) -> list:
    value = data.get(key, [])
    if not isinstance(value, list):
        c.fail(keys or (key,), "expected a list")
    return value


def _tail(exc: Exception) -> str:
    """A scenario error without the file and line it names: the point's scenario is made
    from the sweep, it is no file."""
    text = str(exc)
    text = text.split(": ", 1)[1] if ": " in text else text
    return re.sub(r", line \d+:", ":", text, count=1)


def _show(value) -> str:
    return repr(value) if not isinstance(value, float) else f"{value:g}"


def _numbers(c, axis, keys, key, n=None) -> list:
    value = axis[key]
    if (not isinstance(value, list) or (n is not None and len(value) != n)
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
        c.fail(keys + (key,), f"expected a list of {n or 'some'} numbers, got {value!r}")
    return value


def _axis(c: _Checker, axis: dict, keys: tuple, combine: str, seed: int) -> Axis:
    c.table(axis, keys, AXIS)
    key = c.string(axis, keys + ("key",))
    if not tokens(key):
        c.fail(keys + ("key",), f"{key!r} is not a key path (e.g. obstacles[0].position[1])")
    given = [k for k in ("values", "linspace", *DISTRIBUTIONS) if k in axis]
    if len(given) != 1:
        c.fail(keys, "give exactly one of values, linspace, uniform, normal or integers")
    kind, values, distribution = given[0], None, None
    if kind == "values":
        values = axis["values"]
        if not isinstance(values, list) or not values:
            c.fail(keys + ("values",), "expected a list of at least one value")
    elif kind == "linspace":
        start, stop, n = _numbers(c, axis, keys, "linspace", 3)
        for what, v, allowed in (("start", start, numbers.FINITE),
                                 ("stop", stop, numbers.FINITE), ("count", n, COUNT)):
            why = allowed.why(v)
            if why:
                c.fail(keys + ("linspace",), f"[start, stop, count]: {what}: {why}")
        values = [float(f"{v:.12g}") for v in np.linspace(float(start), float(stop), int(n))]
    else:
        a, b = _numbers(c, axis, keys, kind, 2)
        allowed = INT64 if kind == "integers" else numbers.FINITE
        for v in (a, b):
            if allowed.why(v):
                c.fail(keys + (kind,), allowed.why(v))
        if kind != "integers":
            a, b = float(a), float(b)
        if kind in ("uniform", "integers") and not a < b or kind == "normal" and b <= 0:
            c.fail(keys + (kind,), "expected [low, high] with low < high" if kind != "normal"
                   else "expected [mean, std] with std > 0")
        if kind == "integers" and not (float(a).is_integer() and float(b).is_integer()):
            c.fail(keys + (kind,), "expected two integers")
        distribution = (kind, a, b)
        if combine != "random" or "count" in axis:
            if "count" not in axis:
                c.fail(keys + ("count",), f"a {kind} axis needs count >= 1 (or combine = "
                       "'random')")
            count = c.integer(axis, keys + ("count",), None, allowed=COUNT)
            rng = np.random.default_rng(c.integer(axis, keys + ("seed",), seed,
                                                  allowed=numbers.SEED))
            values = [_plain(v) for v in _draw(rng, distribution, count)]
            distribution = None
    linked = {}
    for other, other_values in c.table(axis.get("with", {}), keys + ("with",),
                                       axis.get("with", {})).items():
        if not tokens(other):
            c.fail(keys + ("with", other), "not a key path")
        if values is None or not isinstance(other_values, list) \
                or len(other_values) != len(values):
            c.fail(keys + ("with", other), f"expected a list of {len(values or ())} values, "
                   "one per value of the axis")
        linked[other] = tuple(other_values)
    return Axis(key, tuple(values) if values is not None else None, distribution, linked)


def _draw(rng: np.random.Generator, distribution: tuple, n: int) -> np.ndarray:
    kind, a, b = distribution
    if kind == "uniform":
        return rng.uniform(a, b, n)
    if kind == "normal":
        return rng.normal(a, b, n)
    return rng.integers(int(a), int(b), n, endpoint=True)


def _first(axis: Axis) -> dict:
    if axis.values is None:
        return {axis.key: _plain(_draw(np.random.default_rng(0), axis.distribution, 1)[0])}
    return {axis.key: axis.values[0], **{k: v[0] for k, v in axis.linked.items()}}


def _metrics(c: _Checker, data: dict, rules: list[str], n_joints: int) -> Metrics:
    """The declared metrics, and the summary metrics the pass rules name."""
    names = _list(c, data, "metrics")
    declared = c.table(data.get("signals", {}), ("signals",), data.get("signals", {}))
    names = names + [r for r in rules if r not in names and summary_metric(r) is not None
                     and r not in declared]
    summary = []
    for name in names:
        if not isinstance(name, str) or summary_metric(name) is None:
            c.fail(("metrics",), f"unknown metric {name!r} (summary metrics: "
                   f"{', '.join(SUMMARY)}, clearance.<obstacle>, arm_clearance.<obstacle>, "
                   "contact_force.<obstacle>)")
        summary.append(name)
    signals = []
    for name, spec in declared.items():
        keys = ("signals", name)
        c.table(spec, keys, SIGNAL)
        text = c.string(spec, keys + ("signal",))
        signal, why = parse_signal(text, n_joints)
        if why:
            c.fail(keys + ("signal",), why)
        stat = c.string(spec, keys + ("stat",), "max")
        if stat not in SignalMetric.STATS:
            c.fail(keys + ("stat",), f"must be one of {', '.join(SignalMetric.STATS)}, got "
                   f"{stat!r}")
        start = c.number(spec, keys + ("from",), 0.0, low=0.0)
        end = c.number(spec, keys + ("to",), math.inf) if "to" in spec else math.inf
        if end <= start:
            c.fail(keys + ("to",), f"must be later than from ({start:g} s)")
        if summary_metric(name) is not None:  # a pass rule naming it would be ambiguous
            c.fail(keys, f"{name!r} is the name of a summary metric; give the signal metric "
                   "another name")
        signals.append(SignalMetric(name, text, signal, stat, start, end))
    if not names and not signals:
        summary = ["tracking_rms_pos", "tracking_max_pos", "tracking_rms_ori", "saturated_steps"]
    return Metrics(tuple(summary), tuple(signals))


def _count(axes, combine: str, samples: int) -> int:
    """The number of points, from the axes alone (Python integers: no overflow)."""
    if combine == "grid":
        return math.prod(len(a.values) for a in axes)
    return len(axes[0].values) if combine == "zip" else samples


def _at(axis, i) -> dict:
    return {axis.key: axis.values[i], **{k: v[i] for k, v in axis.linked.items()}}


def _random(axes, seed: int):
    """The values of the random combination's points, one after another (an endless
    generator: one draw sequence, so point k is the k-th draw)."""
    rng = np.random.default_rng(seed)
    while True:
        point = {}
        for axis in axes:
            if axis.values is None:
                point[axis.key] = _plain(_draw(rng, axis.distribution, 1)[0])
            else:
                point.update(_at(axis, int(rng.integers(len(axis.values)))))
        yield point


class Points(Sequence):
    """A sweep's points, made (and checked) when asked for: a sweep of many points costs no
    memory until it runs, and `--point K` checks only point K."""

    def __init__(self, c, axes, combine, seed, base_data, name, metrics, count):
        self._c, self._axes, self._combine, self._seed = c, axes, combine, seed
        self._base, self._name, self._metrics, self._count = base_data, name, metrics, count
        self._controller = sources_digest()

    def __len__(self) -> int:
        return self._count

    def _values(self, index: int) -> dict:
        axes = self._axes
        if self._combine == "grid":  # itertools.product's order: the last axis fastest
            at, rest = [], index
            for axis in reversed(axes):
                rest, i = divmod(rest, len(axis.values))
                at.append(i)
            return {k: v for axis, i in zip(axes, reversed(at)) for k, v in _at(axis, i).items()}
        if self._combine == "zip":
            return {k: v for axis in axes for k, v in _at(axis, index).items()}
        return next(itertools.islice(_random(axes, self._seed), index, None))

    def __getitem__(self, index: int) -> Point:
        if not -self._count <= index < self._count:
            raise IndexError(index)
        index %= self._count
        return self._point(index, self._values(index))

    def __iter__(self):
        if self._combine == "random":
            for index, values in zip(range(self._count), _random(self._axes, self._seed)):
                yield self._point(index, values)
        else:
            for index in range(self._count):
                yield self[index]

    def _point(self, index: int, values: dict) -> Point:
        c, name, metrics, controller = self._c, self._name, self._metrics, self._controller
        data = copy.deepcopy(self._base)
        data.pop("name", None)
        for key, value in values.items():
            assign(data, key, _plain(value))
        _absolute_files(data, c.path.parent)  # a file set by an axis: relative to the sweep
        text = tomli_w.dumps(data)
        # the controller is part of a run's identity: a sweep resumed after it changed runs again
        run_id = hashlib.sha256((text + controller).encode()).hexdigest()[:16]
        data["name"] = f"{name}-{run_id[:8]}"
        text = tomli_w.dumps({"name": data["name"]}) + text
        where = ", ".join(f"{k} = {_show(v)}" for k, v in values.items())
        try:
            scenario = parse(text, data, c.path.parent / f"{data['name']}.toml")
        except ScenarioError as exc:
            c.fail(("axes",), f"point {index} ({where}): the scenario cannot be run: "
                   f"{_tail(exc)}")
        missing = metrics.missing(scenario)
        if missing:
            c.fail(("metrics",), f"point {index} ({where}): {missing}")
        return Point(index, run_id, {k: _plain(v) for k, v in values.items()}, scenario)
