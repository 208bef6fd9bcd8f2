"""Schedules fitted from a folder of demonstrations, fitted once and then taken from vic's
cache (vic.cache): a run of a scenario does not refit, nor import the fit's libraries."""

from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path

from vic import cache
from vic.demos import trajectory
from vic.learning.options import FitOptions


def fitted_schedule(folder: str | Path, options: FitOptions = FitOptions()) -> Path:
    """The schedule file fitted from the demonstrations in `folder`, fitted once and then
    taken from the cache. The key hashes every input of the fit: the demonstration files'
    names and bytes (and their mouths.toml), the options, the learning code and the numerical
    libraries' versions."""
    folder = Path(folder)
    versions = " ".join(metadata.version(name) for name in ("numpy", "scipy"))
    digest = hashlib.sha256(f"{options!r} {versions}".encode())
    for path in [*sorted(folder.glob("*.csv")), *sorted(folder.glob(trajectory.MOUTHS))]:
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    for path in sorted(Path(__file__).parent.glob("*.py")) + [Path(trajectory.__file__)]:
        digest.update(path.read_bytes())
    out = cache.folder("schedules") / f"{digest.hexdigest()[:16]}.vics"
    if not out.exists():
        from vic.learning.fit import fit_schedule
        from vic.learning.schedule import save

        save(fit_schedule(trajectory.load_folder(folder), options), out)  # whole or none
    return out
