"""One error hierarchy (vic.errors): every error class ends vic-run with its exit code and one
line that names the file, through the command line itself."""

import importlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from vic.cli.main import main
from vic.errors import InputError, Regression, RunError, VicError

ROOT = Path(__file__).resolve().parents[1]
BASELINES = ROOT / "tests" / "baselines"
MODULES = ("vic.logs.recover", "vic.scenario", "vic.demos.trajectory", "vic.learning.schedule", "vic.model.urdf",
           "vic.logs.reader", "vic.logs.recorder", "vic.compare.tube", "vic.controller.export",
           "vic.cosim.fmu", "vic.sweeps.spec", "vic.render.video", "vic.outputs")


def _scenario_error(tmp, mp):
    (tmp / "bad.toml").write_text("duration = -1\n[controller]\ndemonstrations = '.'\n")
    return ["run", str(tmp / "bad.toml")], 2, "bad.toml: duration, line 1: must be > 0"


def _demo_error(tmp, mp):
    folder = tmp / "demos"
    folder.mkdir()
    shutil.copy(ROOT / "scenarios" / "demos" / "give_water" / "give_water_00.csv", folder)
    return ["fit", str(folder), "-o", str(tmp / "s.vics")], 2, "at least 2 needed"


def _schedule_error(tmp, mp):
    (tmp / "bad.vics").write_text("not a schedule\n")
    return ["export", str(tmp / "bad.vics"), "-o", str(tmp / "c.fmu")], 2, \
        "bad.vics: line 1: not a vic schedule"


def _urdf_error(tmp, mp):
    (tmp / "arm.urdf").write_text("<robot name='arm'><link name='base'/></robot>")
    (tmp / "arm.toml").write_text("duration = 1.0\n[robot]\nurdf = 'arm.urdf'\n"
                                  "base_link = 'base'\ntool_link = 'tool'\n"
                                  "ready = [0, 0, 0, 0, 0, 0, 0]\n[controller]\nmode = 0\n")
    return ["run", str(tmp / "arm.toml")], 2, "arm.urdf: no link named 'tool' (the tool link)"


def _log_error(tmp, mp):
    (tmp / "junk.mcap").write_bytes(b"not an mcap file")
    return ["info", str(tmp / "junk.mcap")], 2, "junk.mcap: cannot read the log"


def _compare_error(tmp, mp):
    (tmp / "tol.toml").write_text("[default]\nabs = -1\n")
    push = str(BASELINES / "push.mcap")
    return ["compare", push, push, "--tolerances", str(tmp / "tol.toml")], 2, \
        "tol.toml: default.abs: expected a finite number >= 0"


def _input_error(tmp, mp):
    CliRunner().invoke(main, ["scenarios", "copy", str(tmp)])
    return ["scenarios", "copy", str(tmp)], 2, "exists already"


def _export_error(tmp, mp):
    mp.setenv("CC", str(tmp / "no-such-cc"))
    return ["export", "give_water", "-o", str(tmp / "c.fmu")], 1, "no C compiler found (CC="


def _controller_error(tmp, mp):
    from vic.cosim import fmu

    def refuse(self, vr, parameters):
        raise fmu.ControllerError("mode = 7: expected 0, 1 or 2")
    mp.setattr(fmu.FmuController, "_set_parameters", refuse)
    return ["run", "give_water", "-o", str(tmp / "r.mcap")], 1, \
        "the run stopped early (error: mode = 7: expected 0, 1 or 2)"


def _log_write_error(tmp, mp):
    from vic.logs import mcap_file

    class Full:  # the log's file on a full disk: every write fails
        def __init__(self, file):
            self.file = file

        def write(self, data):
            raise OSError(28, "No space left on device")

        def __getattr__(self, name):
            return getattr(self.file, name)
    write = mcap_file.McapFile._write

    def on_a_full_disk(self, data):  # in the forked writer process too
        if not isinstance(self._file, Full):
            self._file = Full(self._file)
        write(self, data)
    mp.setattr(mcap_file.McapFile, "_write", on_a_full_disk)
    return ["run", "give_water", "-o", str(tmp / "r.mcap")], 1, \
        "r.mcap: writing the log failed: no space left on device"


def _recover_error(tmp, mp):
    (tmp / "junk.mcap").write_bytes(b"not an mcap file")
    return ["recover", str(tmp / "junk.mcap"), "-o", str(tmp / "fixed.mcap")], 2, \
        "junk.mcap: not an MCAP log"


def _interrupted(tmp, mp):
    import signal

    from vic.cosim import runner

    simulate = runner.simulate

    def signalled(setup, sink, **kwargs):  # SIGTERM arrives while the loop runs
        kwargs["progress"] = lambda steps: steps > 1000 and signal.raise_signal(signal.SIGTERM)
        return simulate(setup, sink, **kwargs)
    mp.setattr(runner, "simulate", signalled)
    return ["run", "give_water", "-o", str(tmp / "r.mcap")], 143, \
        "r.mcap: interrupted by SIGTERM; the log holds the 1500 steps that ran (1.500 s)"


def _run_error(tmp, mp):
    return ["codegen", "--check", "-o", str(tmp)], 1, "out of date: wam_model.c"


def _sweep_error(tmp, mp):
    (tmp / "bad.toml").write_text("base = 'give_water'\n[[axes]]\nkey = 'duration'\n"
                                  "values = []\n")
    return ["sweep", str(tmp / "bad.toml"), "-o", str(tmp / "out")], 2, \
        "bad.toml: axes[0].values, line 4: expected a list of at least one value"


def _render_error(tmp, mp):
    return ["render", str(BASELINES / "push.mcap"), "-o", str(tmp / "push.avi")], 2, \
        "push.avi: expected a .gif or .mp4 file name"


def _output_error(tmp, mp):  # a device written through: the write fails, nothing replaced
    return ["recover", str(BASELINES / "push.mcap"), "-o", "/dev/full"], 1, \
        "/dev/full: cannot write: No space left on device"


def _regression(tmp, mp):
    return ["compare", str(BASELINES / "give_water.mcap"),
            str(BASELINES / "give_water_latent.mcap")], 1, "signals left their tolerance tubes"


CASES = {"ScenarioError": _scenario_error, "DemoError": _demo_error,
         "ScheduleError": _schedule_error, "UrdfError": _urdf_error, "LogError": _log_error,
         "CompareError": _compare_error, "InputError": _input_error,
         "ExportError": _export_error, "ControllerError": _controller_error,
         "LogWriteError": _log_write_error, "RunError": _run_error, "Regression": _regression,
         "RecoverError": _recover_error, "Interrupted": _interrupted,
         "SweepError": _sweep_error, "RenderError": _render_error,
         "OutputError": _output_error}


def _subclasses(cls):
    for sub in cls.__subclasses__():
        yield sub
        yield from _subclasses(sub)


def test_every_error_class_has_a_case():
    for module in MODULES:
        importlib.import_module(module)
    assert {c.__name__ for c in _subclasses(VicError)} == set(CASES)


@pytest.mark.parametrize("name", CASES)
def test_each_error_class_exits_with_its_code_and_one_line(name, tmp_path, monkeypatch):
    args, code, message = CASES[name](tmp_path, monkeypatch)
    result = CliRunner().invoke(main, args)
    assert result.exit_code == code, result.output
    errors = [line for line in result.output.splitlines() if line.startswith("Error: ")]
    assert len(errors) == 1 and message in errors[0], result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)


def test_codes_follow_the_hierarchy():
    assert InputError.exit_code == 2 and RunError.exit_code == 1 and Regression.exit_code == 1
    from vic.cosim.fmu import ControllerError
    from vic.scenario import ScenarioError

    assert issubclass(ScenarioError, InputError) and issubclass(ControllerError, RunError)
    assert not issubclass(ScenarioError, ValueError)  # so a ValueError bug is not bad input


def test_a_bug_is_not_reported_as_bad_input(monkeypatch):
    from vic import scenario

    def bug(*args):
        return 1 / 0
    monkeypatch.setattr(scenario, "load", bug)
    result = CliRunner().invoke(main, ["run", "give_water"])
    assert isinstance(result.exception, ZeroDivisionError)
    assert "Error:" not in result.output


def test_the_installed_command_prints_one_line_and_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("duration = 'long'\n[controller]\ndemonstrations = '.'\n")
    exe = Path(sys.executable).with_name("vic-run")
    result = subprocess.run([str(exe), "run", str(bad)], capture_output=True, text=True,
                            timeout=60)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        f"Error: {bad}: duration, line 1: expected a number, got str 'long'"]
