"""Where vic keeps what it can remake: compiled FMU binaries and fitted schedules.

Everything in it is keyed by a hash of all its inputs, so it is never stale, only unused;
deleting the folder costs a rebuild. The folder is the user cache folder platformdirs
knows (on Linux ~/.cache/vic, or under XDG_CACHE_HOME: CI uses a fresh one).
"""

from __future__ import annotations

from pathlib import Path

import platformdirs


def folder(kind: str) -> Path:
    """The cache folder for `kind` ("fmu", "schedules"), created if missing."""
    path = Path(platformdirs.user_cache_dir("vic", appauthor=False)) / kind
    path.mkdir(parents=True, exist_ok=True)
    return path
