"""The installed vic-run console script."""

import shutil
import subprocess
import sys
from pathlib import Path

import vic


def _vic_run(*args):
    beside_python = Path(sys.executable).with_name("vic-run")
    exe = str(beside_python) if beside_python.exists() else shutil.which("vic-run")
    assert exe, "vic-run is not on PATH: install the project as the README says"
    return subprocess.run([exe, *args], capture_output=True, text=True, timeout=120)


def test_version():
    result = _vic_run("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"vic-run, version {vic.__version__}"


def test_help_lists_the_commands():
    result = _vic_run("--help")
    assert result.returncode == 0
    assert "Usage: vic-run" in result.stdout and "codegen" in result.stdout


def test_unknown_command_exits_2_without_traceback():
    result = _vic_run("fly")
    assert result.returncode == 2
    assert "No such command 'fly'" in result.stderr and "Traceback" not in result.stderr


def test_export_command(tmp_path):
    from click.testing import CliRunner
    from fmpy.validation import validate_fmu

    from vic.cli.main import main
    from vic.demos.give_water import demonstrations
    from vic.learning.fit import fit_schedule
    from vic.learning.schedule import save

    schedule = save(fit_schedule(demonstrations(5, seed=1)), tmp_path / "s.vics")
    runner = CliRunner()
    for fmi in ("3", "2"):
        out = tmp_path / f"c{fmi}.fmu"
        result = runner.invoke(main, ["export", str(schedule), "-o", str(out), "--fmi", fmi])
        assert result.exit_code == 0, result.output
        assert validate_fmu(str(out)) == []
    bad = tmp_path / "bad.vics"
    bad.write_text("not a schedule\n")
    result = runner.invoke(main, ["export", str(bad), "-o", str(tmp_path / "x.fmu")])
    assert result.exit_code == 2 and "not a vic schedule" in result.output
    assert not (tmp_path / "x.fmu").exists()


def test_fit_and_export_take_a_scenario_and_a_log_becomes_a_demonstration(tmp_path):
    import dataclasses

    from click.testing import CliRunner

    from vic.cli.main import main
    from vic.demos.trajectory import load
    from vic.learning.schedule import load as load_schedule
    from vic.scenario import load as load_scenario
    from vic.workflows.run import run

    root = Path(__file__).resolve().parents[1]
    runner = CliRunner()
    schedule = tmp_path / "s.vics"
    result = runner.invoke(main, ["fit", str(root / "scenarios" / "push.toml"), "-o", str(schedule)])
    assert result.exit_code == 0, result.output
    assert load_schedule(schedule).r == 3
    result = runner.invoke(main, ["export", str(root / "scenarios" / "push.toml"), "-o",
                                  str(tmp_path / "push.fmu")])
    assert result.exit_code == 0, result.output
    scenario = dataclasses.replace(load_scenario(root / "scenarios" / "give_water.toml"),
                                   duration=0.5, output=tmp_path / "run.mcap")
    run(scenario)
    result = runner.invoke(main, ["demos", "from-log", str(tmp_path / "run.mcap"), "-o",
                                  str(tmp_path / "demo.csv"), "--every", "10"])
    assert result.exit_code == 0, result.output
    demo = load(tmp_path / "demo.csv")
    assert len(demo.t) == 50 and demo.t[1] == 0.01
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = -1\n[controller]\ndemonstrations = '.'\n")
    result = runner.invoke(main, ["fit", str(bad), "-o", str(schedule)])
    assert result.exit_code == 2 and "bad.toml" in result.output


def test_run_into_an_unwritable_place_fails_cleanly(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    root = Path(__file__).resolve().parents[1]
    result = _vic_run("run", str(root / "scenarios" / "give_water.toml"), "-o",
                      str(blocker / "run.mcap"))
    assert result.returncode == 1
    assert "cannot write the log: Not a directory" in result.stderr and "Traceback" not in result.stderr


def test_unwritable_outputs_give_a_message_not_a_traceback(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    root = Path(__file__).resolve().parents[1]
    for args in (["demos", "generate", "-o", str(blocker / "d")],
                 ["fit", str(root / "scenarios" / "demos" / "give_water"), "-o", str(blocker / "s.vics")],
                 ["plot", str(root / "tests" / "baselines" / "push.mcap"), "-o",
                  str(blocker / "p")]):
        result = _vic_run(*args)
        assert result.returncode == 1, args
        assert "Error:" in result.stderr and "Traceback" not in result.stderr, args
