"""Find the vic checkout that commands writing committed files work on (codegen, baselines,
the Foxglove layout, the reproduction report): these exist in a checkout, not in a wheel."""

from __future__ import annotations

import tomllib
from pathlib import Path

from vic import resources
from vic.errors import InputError


def is_checkout(folder: Path) -> bool:
    """Whether `folder` holds vic's sources: pyproject.toml naming vic, fmu_src/ and vic/."""
    try:
        project = tomllib.loads((folder / "pyproject.toml").read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return (project.get("project", {}).get("name") == "vic" and (folder / "fmu_src").is_dir()
            and (folder / "vic").is_dir())


def find(given: str | Path | None = None) -> Path:
    """The checkout: `given` (checked), else the one this vic runs from (an editable
    install). A wheel's vic has none: InputError, as for a folder that is not a checkout."""
    if given is not None:
        folder = Path(given).resolve()
        if not is_checkout(folder):
            raise InputError(f"{folder}: not a vic checkout (expected pyproject.toml of vic, "
                             "fmu_src/ and vic/)")
        return folder
    installed = resources.fmu_sources().parent  # fmu_src/ sits in the checkout's root
    if is_checkout(installed):
        return installed
    raise InputError("this vic is installed from a wheel, not from a checkout: the command "
                     "writes files that a checkout commits; install a clone of vic with "
                     "`pip install -e .` or give --checkout DIR")
