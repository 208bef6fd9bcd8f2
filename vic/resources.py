"""Files that vic ships inside its package, found with importlib.resources: the C sources,
the URDF, the shipped scenarios and their demonstrations. They are plain files in a wheel
and in an editable checkout alike (vic is never imported from a zip)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def path(package: str, *parts: str) -> Path:
    """The file or folder `parts` inside the installed package `package`."""
    return Path(str(resources.files(package).joinpath(*parts)))


def fmu_sources() -> Path:
    """The controller's C sources (fmu_src/ of the checkout)."""
    return path("vic.fmu_src")


def urdf(name: str = "wam7.urdf") -> Path:
    """A shipped robot's URDF (plant/NAME of the checkout; default the WAM's)."""
    return path("vic.plant", name)


def scenarios() -> Path:
    """The folder of the shipped scenarios (scenarios/ of the checkout)."""
    return path("vic.scenarios")


def shipped_scenarios() -> dict[str, Path]:
    """Shipped scenario name -> file, sorted by name."""
    return {p.stem: p for p in sorted(scenarios().glob("*.toml"))}


def shipped_sweeps() -> dict[str, Path]:
    """Shipped sweep name -> file (scenarios/sweeps/ of the checkout), sorted by name."""
    return {p.stem: p for p in sorted((scenarios() / "sweeps").glob("*.toml"))}
