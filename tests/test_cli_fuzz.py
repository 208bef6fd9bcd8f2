"""A seeded fuzz of the command line (issue 20): every numeric option of run, fit, render,
compare, sweep and demos, and the numbers of scenario, sweep and tolerance files, mutated to
NaN, infinities, 0, negatives, 1e300, 1e-300, huge counts and wrong types. Each case runs
`vic-run` under a memory limit and a timeout and must end with exit 0, 1 or 2, no traceback,
one error line, no partial file, and its inputs unchanged. Tables given values of other
types too. CASES cases in all (docs/usage.md)."""

import concurrent.futures
import hashlib
import random
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "tests" / "baselines" / "push.mcap"
DEMOS = ROOT / "scenarios" / "demos" / "give_water"
EXE = Path(sys.executable).with_name("vic-run")
MEMORY = 4 << 30  # bytes of address space a case may take
TIMEOUT = 180  # s a case may take (a hang fails it)
SEED = 20
VALUES = ["nan", "inf", "-inf", "0", "-1", "1e300", "-1e300", "1e-300", "99999999999999999999",
          "2.5", "0.5", "3", "'text'", "true", "[]"]  # TOML literals; options take them bare
PER_FAMILY = 60

SCENARIO = """duration = {duration}
step = {step}
seed = {seed}
[robot]
joint_damping = {joint_damping}
[controller]
demonstrations = "demos"
period = {period}
k_avoid = {k_avoid}
[[obstacles]]
name = "ball"
radius = {radius}
position = [{x}, 0.0, 0.4]
appear = {appear}
[[pushes]]
force = [{force}, 0, 0]
start = {push_start}
duration = {push_duration}
[scene]
mouth = [0.5, {mouth_y}, 0.4]
"""
SCENARIO_DEFAULTS = {"duration": "0.05", "step": "0.001", "seed": "0", "joint_damping": "0.0",
                     "period": "0.1", "k_avoid": "1.0", "radius": "0.05", "x": "0.5",
                     "appear": "0.0", "force": "1.0", "push_start": "0.01",
                     "push_duration": "0.01", "mouth_y": "0.0"}

SWEEP = """base = "one_obstacle"
seed = {seed}
pass = ["tracking_max_pos <= {rule}"]
[set]
duration = {duration}
[signals.peak]
signal = "|force|"
from = {start}
[[axes]]
key = "obstacles[0].position[1]"
linspace = [{low}, 0.02, {count}]
[[axes]]
key = "controller.k_avoid"
uniform = [1.0, {high}]
count = {draws}
"""
SWEEP_DEFAULTS = {"seed": "0", "rule": "0.01", "duration": "0.1", "start": "0.0",
                  "low": "-0.02", "count": "2", "high": "5.0", "draws": "2"}

TOLERANCES = """[default]
abs = {abs}
rel = {rel}
time = {time}
[[signals]]
match = "/ee/*"
abs = {signal_abs}
time = {signal_time}
"""
TOLERANCE_DEFAULTS = {"abs": "1e-6", "rel": "1e-4", "time": "0.002", "signal_abs": "1e-6",
                      "signal_time": "0.002"}

OPTIONS = {  # command -> (arguments before the option, {option: default})
    "fit": (["fit", "demos", "-o", "out/s.vics"],
            ["--period", "--keep", "--scalar-samples", "--apparent-mass", "--apparent-inertia",
             "--r"]),
    "render": (["render", "log.mcap", "-o", "out/v.gif", "--size", "64x36"],
               ["--fps", "--speed", "--from", "--to"]),
    "demos": (["demos", "from-log", "log.mcap", "-o", "out/d.csv"], ["--every"]),
    "generate": (["demos", "generate", "-o", "out/demos"], ["-n", "--seed"]),
    "sweep": (["sweep", "obstacle_offset", "-o", "out/p.toml", "--point"], [""]),
}


def _file_case(rng, template, defaults, name, command):
    slot = rng.choice(sorted(defaults))
    value = rng.choice(VALUES)
    return {"id": f"{name}:{slot}={value}", "files": {name: template.format(
        **{**defaults, slot: value})}, "args": command}


def _option_case(rng, family):
    before, options = OPTIONS[family]
    option, value = rng.choice(options), rng.choice(VALUES).strip("'")
    args = before + ([option] if option else []) + [value]
    return {"id": f"{' '.join(before[:2])} {option} {value}".strip(), "files": {}, "args": args}


STRUCTURE = {  # file -> its tables and arrays, each replaced by a value of another type
    "x.toml": (SCENARIO, SCENARIO_DEFAULTS, ["run", "x.toml", "-o", "out/r.mcap"],
               ["robot", "controller", "obstacles", "pushes", "scene"]),
    "s.toml": (SWEEP, SWEEP_DEFAULTS, ["sweep", "s.toml", "--point", "1", "-o", "out/p.toml"],
               ["set", "signals", "axes", "pass", "seed"]),
    "t.toml": (TOLERANCES, TOLERANCE_DEFAULTS,
               ["compare", "log.mcap", "log.mcap", "--tolerances", "t.toml"],
               ["default", "signals"]),
}
WRONG_TYPES = ["3", "'text'", "[1]", "{}", "[{}]"]


def _without(text: str, key: str) -> str:
    """`text` without its table or array of tables `key` ([key], [key.x], [[key]]) or its
    top-level `key = ...` line."""
    out, skipping = [], False
    for line in text.splitlines():
        header = line.strip("[]") if line.startswith("[") else None
        if header is not None:
            skipping = header == key or header.startswith(key + ".")
        elif not skipping and line.split(" = ")[0] == key and not any(
                o.startswith("[") for o in out):
            continue
        if not skipping:
            out.append(line)
    return "\n".join(out) + "\n"


def _structure_cases() -> list[dict]:
    out = []
    for name, (template, defaults, command, keys) in STRUCTURE.items():
        for key in keys:
            for value in WRONG_TYPES:
                text = f"{key} = {value}\n" + _without(template.format(**defaults), key)
                out.append({"id": f"{name}:{key}={value}", "files": {name: text},
                            "args": command})
    return out


def cases() -> dict[str, list[dict]]:
    rng = random.Random(SEED)
    return {
        "scenario": [_file_case(rng, SCENARIO, SCENARIO_DEFAULTS, "x.toml",
                                ["run", "x.toml", "-o", "out/r.mcap"]) for _ in range(PER_FAMILY)],
        "sweep": [_file_case(rng, SWEEP, SWEEP_DEFAULTS, "s.toml",
                             ["sweep", "s.toml", "--point", "1", "-o", "out/p.toml"])
                  for _ in range(PER_FAMILY)],
        "tolerances": [_file_case(rng, TOLERANCES, TOLERANCE_DEFAULTS, "t.toml",
                                  ["compare", "log.mcap", "log.mcap", "--tolerances", "t.toml",
                                   "--report", "out/report"]) for _ in range(PER_FAMILY)],
        "options": [_option_case(rng, rng.choice(sorted(OPTIONS)))
                    for _ in range(2 * PER_FAMILY)],
        "structure": _structure_cases(),
    }


CASES = sum(len(v) for v in cases().values())


def _digest(folder: Path) -> dict:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and "out" not in p.parts}


def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def _run(case: dict, folder: Path) -> str:
    """'' if the case behaved, else what went wrong."""
    folder.mkdir()
    shutil.copy(LOG, folder / "log.mcap")
    shutil.copytree(DEMOS, folder / "demos")
    for name, text in case["files"].items():
        (folder / name).write_text(text)
    (folder / "out").mkdir()
    before = _digest(folder)
    try:
        result = subprocess.run([str(EXE), *case["args"]], capture_output=True, text=True,
                                cwd=folder, timeout=TIMEOUT, preexec_fn=_limits)
    except subprocess.TimeoutExpired:
        return f"{case['id']}: no end after {TIMEOUT} s"
    problems = []
    if result.returncode not in (0, 1, 2):
        problems.append(f"exit {result.returncode}")
    if "Traceback" in result.stderr or "MemoryError" in result.stderr:
        problems.append("a traceback")
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error: ")]
    if result.returncode and len(errors) != 1:
        problems.append(f"{len(errors)} error lines")
    partial = [str(p) for p in folder.rglob("*") if "partial" in p.name or ".part." in p.name]
    if partial:
        problems.append(f"partial files {partial}")
    if _digest(folder) != before:
        problems.append("an input changed")
    if not problems:
        return ""
    return f"{case['id']}: {', '.join(problems)}\n{result.stderr[-2000:]}"


@pytest.mark.parametrize("family", sorted(cases()))
def test_fuzzed_numbers_end_cleanly(tmp_path, family):
    chosen = cases()[family]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        found = list(pool.map(lambda kc: _run(kc[1], tmp_path / f"case{kc[0]}"),
                              enumerate(chosen)))
    failures = [f for f in found if f]
    assert not failures, f"{len(failures)} of {len(chosen)} cases:\n" + "\n".join(failures)
