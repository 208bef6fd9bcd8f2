"""Outputs (vic.outputs, issue 20): never a device, a folder or an input replaced; symlinks
kept; a failed write names the file and leaves no partial file; a scenario's output that
cannot be used is refused before any work; a log that would not fit is refused."""

import os
import resource
import shutil
import socket
import stat
import subprocess
import sys
import threading
from pathlib import Path
from types import SimpleNamespace

import pytest
from click.testing import CliRunner

from vic.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
LOG = ROOT / "tests" / "baselines" / "push.mcap"
DEMOS = ROOT / "scenarios" / "demos" / "give_water"
root_only = pytest.mark.skipif(os.geteuid() != 0, reason="device nodes need root (CI runs as root)")


def _cli(args):
    return CliRunner().invoke(main, [str(a) for a in args])


def _vic_run(*args, limit_bytes=None, cwd=None):
    def limit():
        if limit_bytes is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
    exe = Path(sys.executable).with_name("vic-run")
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                          timeout=300, preexec_fn=limit, cwd=cwd)


def _one_error_line(result, code):
    assert result.returncode == code, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("Error: ") and "Traceback" not in \
        result.stderr, result.stderr
    return lines[0]


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if "partial" in p.name or ".part" in p.name)


def _schedule(tmp_path) -> Path:
    out = tmp_path / "s.vics"
    assert _cli(["fit", DEMOS, "-o", out]).exit_code == 0
    return out


# -- outputs that are no regular file -------------------------------------------------------


@root_only
@pytest.mark.parametrize("command", ["recover", "export", "demos-from-log", "fit"])
def test_a_device_is_written_through_never_replaced(tmp_path, command):
    null = tmp_path / "null"
    os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # /dev/null's numbers
    full = tmp_path / "full"
    os.mknod(full, 0o666 | stat.S_IFCHR, os.makedev(1, 7))  # /dev/full's
    args = {"recover": ["recover", LOG, "-o"], "export": ["export", _schedule(tmp_path), "-o"],
            "demos-from-log": ["demos", "from-log", LOG, "-o"], "fit": ["fit", DEMOS, "-o"]}
    assert _vic_run(*args[command], null).returncode == 0
    line = _one_error_line(_vic_run(*args[command], full), 1)
    assert f"{full}: cannot write: No space left on device" in line
    for node in (null, full):
        assert stat.S_ISCHR(node.lstat().st_mode)  # still the device
    assert _leftovers(tmp_path) == []


def test_a_fifo_is_written_through(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    result = _vic_run("recover", LOG, "-o", fifo)
    reader.join(60)
    assert result.returncode == 0, result.stderr
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    _vic_run("recover", LOG, "-o", tmp_path / "plain.mcap")
    assert got[0] == (tmp_path / "plain.mcap").read_bytes()


def test_a_fifo_that_no_process_reads_is_an_error_not_a_hang(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    line = _one_error_line(_vic_run("recover", LOG, "-o", fifo), 1)
    assert f"{fifo}: a FIFO that no process reads" in line
    assert stat.S_ISFIFO(fifo.lstat().st_mode) and _leftovers(tmp_path) == []


@pytest.mark.parametrize("kind", ["folder", "socket"])
def test_a_folder_or_a_socket_is_refused(tmp_path, kind):
    target = tmp_path / "target"
    if kind == "folder":
        target.mkdir()
        (target / "keep.txt").write_text("mine")
    else:
        sock = socket.socket(socket.AF_UNIX)
        sock.bind(str(target))
    for args in (["recover", LOG, "-o", target], ["render", LOG, "-o", f"{target}"],
                 ["demos", "from-log", LOG, "-o", target],
                 ["plot-stiffness", _schedule(tmp_path), "-o", target]):
        result = _cli(args)
        assert result.exit_code == 2, (args, result.output)
    if kind == "folder":
        assert (target / "keep.txt").read_text() == "mine"
    else:
        assert stat.S_ISSOCK(target.lstat().st_mode)
        sock.close()


def test_a_symlink_writes_its_target_and_stays(tmp_path):
    target = tmp_path / "real.mcap"
    target.write_text("old")
    link = tmp_path / "link.mcap"
    link.symlink_to(target)
    assert _cli(["recover", LOG, "-o", link]).exit_code == 0
    assert link.is_symlink() and target.stat().st_size > 1000
    assert _cli(["info", link]).exit_code == 0


# -- an output that is an input -------------------------------------------------------------


def test_an_output_that_is_an_input_is_refused(tmp_path):
    log = tmp_path / "x.gif"
    shutil.copy(LOG, log)
    (tmp_path / "hard.mcap").hardlink_to(log)
    (tmp_path / "soft.mcap").symlink_to(log)
    (tmp_path / "sub").mkdir()
    original = log.read_bytes()
    schedule = _schedule(tmp_path)
    demos = tmp_path / "demos"
    shutil.copytree(DEMOS, demos)
    cases = [["render", log, "-o", log], ["render", tmp_path / "hard.mcap", "-o", log],
             ["recover", tmp_path / "soft.mcap", "-o", log],
             ["recover", log, "-o", tmp_path / "sub" / ".." / "x.gif"],
             ["demos", "from-log", log, "-o", tmp_path / "hard.mcap"],
             ["plot", log, "-o", tmp_path / "sub"],  # (a folder: its PNGs are no input)
             ["export", schedule, "-o", schedule], ["plot-stiffness", schedule, "-o", schedule],
             ["fit", demos, "-o", demos / "give_water_03.csv"]]
    for args in cases[:5] + cases[6:]:
        result = _cli(args)
        assert result.exit_code == 2 and "is an input of this command" in result.output, \
            (args, result.output)
    assert log.read_bytes() == original
    assert (demos / "give_water_03.csv").read_bytes() == (DEMOS / "give_water_03.csv").read_bytes()
    assert _cli(cases[5]).exit_code == 0


def test_a_scenario_whose_output_is_its_own_input_or_a_folder_is_refused_first(tmp_path):
    schedule = _schedule(tmp_path)
    (tmp_path / "runs").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    for output, message in [(".", "is a folder"), ("x.toml", "is an input of this command"),
                            ("x.txt", "must end in .mcap"),
                            ("runs", "is a folder")]:
        scenario = tmp_path / "x.toml"
        scenario.write_text(f'duration = 0.5\noutput = "{output}"\n[controller]\n'
                            'schedule = "s.vics"\n')
        result = _cli(["run", scenario])
        assert result.exit_code == 2 and message in result.output, (output, result.output)
        assert sorted(p.name for p in tmp_path.iterdir()) == sorted({*before, "x.toml"})
        assert not any((tmp_path / "runs").iterdir())
    assert schedule.read_text().startswith("vic-schedule")
    # a given schedule is not written: a log beside it with its name is fine
    scenario.write_text('duration = 0.05\noutput = "s.mcap"\n[controller]\nschedule = "s.vics"\n')
    result = _cli(["run", scenario])
    assert result.exit_code == 0, result.output
    assert schedule.read_text().startswith("vic-schedule")


# -- failed writes ----------------------------------------------------------------------------


def test_a_failed_write_names_the_file_and_leaves_no_partial_file(tmp_path, small_sweep):
    schedule = _schedule(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    for args, name in [(["recover", LOG, "-o", out / "r.mcap"], "r.mcap"),
                       (["export", schedule, "-o", out / "c.fmu"], "c.fmu"),
                       (["fit", DEMOS, "-o", out / "s.vics"], "s.vics"),
                       (["render", LOG, "-o", out / "v.gif", "--size", "320x180"], "v.gif"),
                       (["sweep", small_sweep, "--point", "1", "-o", out / "p.toml"], "p.toml"),
                       (["demos", "from-log", LOG, "-o", out / "d.csv"], "d.csv")]:
        line = _one_error_line(_vic_run(*args, limit_bytes=300), 1)
        assert f"{out / name}: cannot write: File too large" in line, line
        assert list(out.iterdir()) == [], (args, list(out.iterdir()))


def test_a_run_whose_log_would_not_fit_is_refused(tmp_path, monkeypatch):
    from vic.logs import size

    monkeypatch.setattr(size.shutil, "disk_usage", lambda p: SimpleNamespace(free=5_000_000))
    result = _cli(["run", "give_water", "-o", tmp_path / "r.mcap"])  # 11 000 steps: ~8 MB
    assert result.exit_code == 2, result.output
    assert "would take about 8 MB, and 5 MB are free" in result.output
    assert list(tmp_path.iterdir()) == []


def test_the_log_size_estimate_stays_above_every_baseline():
    from vic.logs import size
    from vic.logs.reader import read

    for log in sorted((ROOT / "tests" / "baselines").glob("*.mcap")):
        run = read(log)
        estimate = size.estimate(len(run.t), len(run.obstacles[0][1]) if run.obstacles else 0)
        assert log.stat().st_size < estimate < 1.5 * log.stat().st_size, log.name


@pytest.fixture
def small_sweep(tmp_path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text('base = "one_obstacle"\n[set]\nduration = 0.2\n[[axes]]\n'
                    'key = "controller.k_avoid"\nvalues = [1.0, 2.0]\n')
    return path


def test_a_sweep_whose_writes_fail_names_the_file_and_leaves_no_partial_file(tmp_path,
                                                                            small_sweep):
    out = tmp_path / "out"
    line = _one_error_line(_vic_run("sweep", small_sweep, "--in-process", "-o", out,
                                    limit_bytes=300), 1)
    assert line.startswith("Error: /") and ": cannot write: File too large" in line, line
    assert _leftovers(tmp_path) == []
