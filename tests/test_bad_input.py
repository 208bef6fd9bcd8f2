"""Bad numbers and runaway work (issue 20, classes 5-11): NaN and out-of-range numbers in
options, scenario, sweep and tolerance files are exit 2 naming the field, before any work
and without a traceback; work sized by a number is bounded before it starts; a signal at
start-up ends any command with 128 + N and leaves nothing half-written."""

import hashlib
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from processes import wait_until_catching, wait_until_gone

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "tests" / "baselines" / "push.mcap"
DEMOS = ROOT / "scenarios" / "demos" / "give_water"
EXE = Path(sys.executable).with_name("vic-run")
MEMORY = 3 << 30  # bytes of address space a refused command may take (its imports fit)


def _limits():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def vic_run(*args, cwd=None, timeout=120):
    return subprocess.run([str(EXE), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, preexec_fn=_limits, cwd=cwd)


def refused(result, *words):
    """Exit 2 with one line naming `words`, no traceback."""
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: "), result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def _digest(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


SCENARIO = """duration = 0.05
[controller]
demonstrations = "{demos}"
[[obstacles]]
name = "ball"
radius = 0.05
position = [0.5, 0.0, 0.4]
"""


# -- class 5: NaN anywhere a number is read -------------------------------------------------


@pytest.mark.parametrize("tolerances, field", [
    ("[default]\nrel = nan\n", "default.rel"), ("[default]\nabs = nan\n", "default.abs"),
    ("[[signals]]\nmatch = '/ee/*'\nrel = nan\n", "signals[0].rel"),
    ("[[signals]]\nmatch = '*'\nabs = inf\n", "signals[0].abs"),
    ("[default]\ntime = nan\n", "default.time"), ("[default]\ntime = 1e5\n", "default.time"),
    ("[default]\ntime = -0.1\n", "default.time"), ("[default]\nrel = 'big'\n", "default.rel")])
def test_nan_and_bad_tolerances_are_refused(tmp_path, tolerances, field):
    path = tmp_path / "tol.toml"
    path.write_text(tolerances)
    refused(vic_run("compare", LOG, LOG, "--tolerances", path), str(path), field)


@pytest.mark.parametrize("old, new, field", [
    ("duration = 0.05", "duration = nan", "duration"),
    ("duration = 0.05", "duration = inf", "duration"),
    ("duration = 0.05", "duration = 0.05\nstep = nan", "step"),
    ("[controller]", "[controller]\nk_avoid = nan", "controller.k_avoid"),
    ("[controller]", "[controller]\nperiod = nan", "controller.period"),
    ("[controller]", "[controller]\nperiod = 1000.0", "controller.period"),
    ("position = [0.5, 0.0, 0.4]", "waypoints = [[0, nan, 0, 0.4]]", "obstacles[0].waypoints"),
    ("radius = 0.05", "radius = -inf", "obstacles[0].radius"),
    ("", "[[pushes]]\nforce = [nan, 0, 0]\nstart = 0\nduration = 1", "pushes[0].force"),
    ("duration = 0.05", "duration = 0.05\nseed = -1", "seed"),
    ("duration = 0.05", "duration = 0.05\nseed = 9223372036854775808", "seed"),
    ("", "[scene]\nmouth = [0.5, inf, 0.4]", "scene.mouth"),
    ("", "[scene]\nglass = true\nglass_axis = [1.0, 1.0, 0.0]", "scene.glass_axis"),
    ("", "[scene]\nglass_axis = [1.0, 0.0, 0.0]", "scene.glass_axis")])
def test_nan_and_bad_numbers_in_a_scenario_are_refused(tmp_path, old, new, field):
    text = SCENARIO.format(demos=DEMOS)
    text = text.replace(old, new, 1) if old else text + new + "\n"
    path = tmp_path / "bad.toml"
    path.write_text(text)
    refused(vic_run("run", path), str(path), field)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]  # nothing written


@pytest.mark.parametrize("args, words", [
    (["fit", DEMOS, "--keep", "nan"], ["--keep", "nan"]),
    (["fit", DEMOS, "--apparent-mass", "nan"], ["--apparent-mass"]),
    (["fit", DEMOS, "--apparent-inertia", "inf"], ["--apparent-inertia"]),
    (["fit", DEMOS, "--period", "1e-9"], ["--period"]),
    (["fit", DEMOS, "--period", "1000"], ["--period"]),
    (["fit", DEMOS, "--period", "inf"], ["--period"]),
    (["fit", DEMOS, "--scalar-samples", "100000000"], ["--scalar-samples"]),
    (["fit", DEMOS, "--period", "0.001", "--scalar-samples", "5000"], ["scalar samples in all"]),
    (["render", LOG, "--fps", "nan"], ["--fps"]), (["render", LOG, "--speed", "nan"], ["--speed"]),
    (["render", LOG, "--speed", "1e-9"], ["--speed"]),
    (["render", LOG, "--speed", "0.001", "--fps", "120"], ["frames", "at most 100000"]),
    (["render", LOG, "--from", "nan"], ["--from"]),
    (["demos", "generate", "-n", "1e300"], ["--count"]),
    (["demos", "generate", "--seed", "-1"], ["--seed"]),
    (["demos", "from-log", LOG, "--every", "0"], ["--every"]),
    (["sweep", "obstacle_offset", "--workers", "1000000"], ["--workers"]),
    (["sweep", "obstacle_offset", "--point", "-1"], ["--point"])])
def test_bad_numeric_options_are_refused_before_any_work(tmp_path, args, words):
    out = tmp_path / ("out.gif" if args[0] == "render" else "out")
    refused(vic_run(*args, "-o", out), *words)
    assert list(tmp_path.iterdir()) == []


# -- sweeps: classes 5-7 and 10 --------------------------------------------------------------


@pytest.mark.parametrize("body, words", [
    ('seed = -1\n[[axes]]\nkey = "duration"\nvalues = [0.1]\n', ["seed", ">= 0"]),
    ('pass = ["clearance.ball >= nan"]\n[[axes]]\nkey = "duration"\nvalues = [0.1]\n',
     ["pass", "nan"]),
    ('pass = ["clearance.ball >= inf"]\n[[axes]]\nkey = "duration"\nvalues = [0.1]\n',
     ["pass", "inf"]),
    ('[signals.tracking_max_pos]\nsignal = "|force|"\n[[axes]]\nkey = "duration"\n'
     'values = [0.1]\n', ["signals.tracking_max_pos", "name of a summary metric"]),
    ('[signals."clearance.ball"]\nsignal = "|force|"\n[[axes]]\nkey = "duration"\n'
     'values = [0.1]\n', ["name of a summary metric"]),
    ('[[axes]]\nkey = "duration"\nlinspace = [0.1, 1, 1e12]\n', ["count", "100000"]),
    ('[[axes]]\nkey = "duration"\nlinspace = [nan, 1, 3]\n', ["start", "nan"]),
    ('[[axes]]\nkey = "duration"\nuniform = [0.1, inf]\ncount = 3\n', ["uniform"]),
    ('[[axes]]\nkey = "duration"\nuniform = [0.1, 1]\ncount = 10000000\n', ["count"]),
    ('[[axes]]\nkey = "duration"\nuniform = [0.1, 1]\ncount = 3\nseed = -5\n', ["seed"]),
    ('combine = "random"\nsamples = 100000000\n[[axes]]\nkey = "duration"\n'
     'uniform = [0.1, 1]\n', ["samples"]),
    ('[[axes]]\nkey = "duration"\nlinspace = [0.1, 1, 10000]\n[[axes]]\n'
     'key = "controller.k_avoid"\nlinspace = [1, 10, 1000]\n',
     ["10000000 points (10000 x 1000)", "at most 100000"]),
    ('[[axes]]\nkey = "duration"\nlinspace = [0.1, 1, 1000]\n[[axes]]\n'
     'key = "controller.k_avoid"\nlinspace = [1, 10, 1000]\n[[axes]]\nkey = "step"\n'
     'linspace = [0.001, 0.002, 1000]\n', ["1000000000 points"]),
    ('[[axes]]\nkey = "duration"\nvalues = [nan]\n', ["duration", "finite"])])
def test_bad_sweeps_are_refused_at_once_in_bounded_memory(tmp_path, body, words):
    path = tmp_path / "bad.toml"
    path.write_text('base = "one_obstacle"\n' + body)
    refused(vic_run("sweep", path, "-o", tmp_path / "out"), str(path), *words)
    assert not (tmp_path / "out").exists()


def test_a_large_sweep_plans_lazily(tmp_path):
    """90 000 points within the limit: point K is made alone, in well under the memory of
    all (the grid's order is itertools.product's)."""
    from vic.sweeps import spec

    path = tmp_path / "large.toml"
    path.write_text('base = "one_obstacle"\n[[axes]]\nkey = "obstacles[0].position[1]"\n'
                    'linspace = [-0.1, 0.1, 300]\n[[axes]]\nkey = "controller.k_avoid"\n'
                    'linspace = [1, 10, 300]\n')
    result = vic_run("sweep", path, "--point", "89999", "-o", tmp_path / "p.toml")
    assert result.returncode == 0, result.stderr
    text = (tmp_path / "p.toml").read_text()
    assert "obstacles[0].position[1] = 0.1, controller.k_avoid = 10" in text.splitlines()[0]
    loaded = spec.load(path)
    assert len(loaded.points) == 90_000
    values = loaded.points[301].values  # the second value of each axis
    assert values["obstacles[0].position[1]"] == pytest.approx(-0.1 + 0.2 / 299)
    assert values["controller.k_avoid"] == pytest.approx(1 + 9 / 299)
    assert loaded.points[-1].index == 89_999


# -- class 8: runs that would not end or not fit ----------------------------------------------


@pytest.mark.parametrize("duration, step, words", [
    ("1e9", "0.001", ["1e+12 steps", "1 to 10000000"]), ("1e300", "0.001", ["steps"]),
    ("10.0", "1e-9", ["1e+10 steps"]), ("1e-9", "0.001", ["1e-06 steps"])])
def test_a_run_of_too_many_or_no_steps_is_refused(tmp_path, duration, step, words):
    path = tmp_path / "long.toml"
    path.write_text(f"duration = {duration}\nstep = {step}\n" + SCENARIO.format(demos=DEMOS)
                    .split("\n", 1)[1])
    refused(vic_run("run", path), str(path), "duration", *words)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["long.toml"]


# -- class 11: a signal at start-up ---------------------------------------------------------


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("delay", [0.05, 0.4, 1.0])
@pytest.mark.parametrize("command", ["run", "render", "fit", "compare", "sweep"])
def test_a_signal_at_start_up_exits_128_plus_n_and_leaves_nothing(tmp_path, command, delay,
                                                                    signum):
    out = tmp_path / "out"
    out.mkdir()
    args = {"run": ["run", "one_obstacle", "-o", out / "r.mcap"],
            "render": ["render", LOG, "-o", out / "v.gif", "--size", "320x180"],
            "fit": ["fit", DEMOS, "-o", out / "s.vics"],
            "compare": ["compare", LOG, LOG, "--report", out / "report"],
            "sweep": ["sweep", "obstacle_offset", "--in-process", "-o", out / "sweep"]}[command]
    inputs = _digest(DEMOS)
    process = subprocess.Popen([str(EXE), *map(str, args)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    # From vic-run's first line on (before it, Python's start-up: the OS's default action).
    wait_until_catching(process.pid, signal.SIGTERM)
    time.sleep(delay)
    process.send_signal(signum)
    _, err = process.communicate(timeout=120)
    if process.returncode == 0:  # it finished before the signal came: nothing to check
        return
    assert process.returncode == 128 + signum, err
    lines = err.strip().splitlines()
    assert lines and lines[-1].startswith("Error: ") and "Traceback" not in err, err
    assert "Aborted" not in err
    assert wait_until_gone(process.pid) == []
    left = [p.name for p in out.rglob("*") if "partial" in p.name or p.suffix == ".part"]
    assert left == []
    if command == "run":  # a run stopped before its loop leaves no log; in it, a finished one
        assert not (out / "r.mcap").exists() or subprocess.run(
            [str(EXE), "info", out / "r.mcap"], capture_output=True).returncode == 0
    assert _digest(DEMOS) == inputs


def test_a_run_into_a_device_is_refused_in_one_line():
    refused(vic_run("run", "give_water", "-o", "/dev/null"), "/dev/null",
            "the log must be a regular file")


def test_a_signal_inside_a_c_extension_callback_is_a_stop(tmp_path, monkeypatch):
    """CasADi's DM -> numpy conversion calls back into Python; a signal handler's Stopped
    raised there comes out as SystemError (seen once in CI). It is still a stop: 128 + N, one
    line, nothing written."""
    import vic.learning.fit as fit
    from vic.cli.main import main
    from vic.stop import Stopped

    def stopped_in_c(*args, **kwargs):
        try:
            raise Stopped(signal.SIGTERM)
        except Stopped as exc:
            raise SystemError("<function DM.__array__> returned a result with an exception "
                              "set") from exc

    monkeypatch.setattr(fit, "fit_schedule", stopped_in_c)
    out = tmp_path / "s.vics"
    code = main(["fit", str(DEMOS), "-o", str(out)], standalone_mode=False)
    assert code == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []
