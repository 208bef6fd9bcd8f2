"""Where vic keeps what it can remake: compiled FMU binaries and fitted schedules.

Everything in it is keyed by a hash of all its inputs, so it is never stale, only unused;
deleting the folder costs a rebuild. XDG_CACHE_HOME moves it (CI uses a fresh one).
"""

from __future__ import annotations

import os
from pathlib import Path


def folder(kind: str) -> Path:
    """The cache folder for `kind` ("fmu", "schedules"), created if missing."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    path = Path(base) / "vic" / kind
    path.mkdir(parents=True, exist_ok=True)
    return path
