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
