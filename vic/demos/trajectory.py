"""One demonstration: a TCP trajectory, and its on-disk format (docs/learning.md).

A demonstration file is CSV with the header `t,x,y,z,qw,qx,qy,qz`, one row per sample:
time (s, starting at 0, strictly increasing), TCP position (m, base frame) and unit
quaternion (w, x, y, z; base frame from tool frame). A demonstration set is a folder of them,
with, optionally, `mouths.toml` beside them: the person's mouth (m, base frame) in each,
`"FILE.csv" = [x, y, z]`.
"""

from __future__ import annotations

import csv
import dataclasses
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vic import outputs
from vic.errors import InputError

HEADER = ("t", "x", "y", "z", "qw", "qx", "qy", "qz")
MIN_SAMPLES = 10
UNIT_TOLERANCE = 1e-6


class DemoError(InputError):
    """A demonstration file that cannot be used; the message names the file and the reason."""


@dataclass(frozen=True)
class Trajectory:
    t: np.ndarray  # (T,) s
    position: np.ndarray  # (T, 3) m
    quat: np.ndarray  # (T, 4) w, x, y, z
    source: str = ""
    mouth: np.ndarray | None = None  # (3,) m, the person's mouth when it was recorded

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])


def save(traj: Trajectory, path: str | Path) -> Path:
    """Write `traj` as a demonstration CSV file."""
    table = np.column_stack([traj.t, traj.position, traj.quat])
    with outputs.writing(path, what="demonstration") as partial:
        np.savetxt(partial, table, delimiter=",", header=",".join(HEADER), comments="",
                   fmt="%.17g")
    return Path(path)


def load(path: str | Path) -> Trajectory:
    """Read and check one demonstration file."""
    path = Path(path)
    try:
        with path.open(newline="") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise DemoError(f"{path}: cannot read: {exc}") from None
    if not rows or tuple(c.strip() for c in rows[0]) != HEADER:
        raise DemoError(f"{path}: line 1: expected the header {','.join(HEADER)}")
    values = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(HEADER):
            raise DemoError(f"{path}: line {line}: expected {len(HEADER)} values, got {len(row)}")
        try:
            values.append([float(v) for v in row])
        except ValueError:
            raise DemoError(f"{path}: line {line}: not a number in {row}") from None
    table = np.array(values).reshape(-1, len(HEADER))
    _check(table, path)
    return Trajectory(table[:, 0], table[:, 1:4], table[:, 4:8], source=path.name)


def _check(table: np.ndarray, path: Path) -> None:
    if len(table) < MIN_SAMPLES:
        raise DemoError(f"{path}: {len(table)} samples, at least {MIN_SAMPLES} needed")
    bad = np.flatnonzero(~np.isfinite(table).all(axis=1))
    if bad.size:
        raise DemoError(f"{path}: line {bad[0] + 2}: non-finite value")
    if table[0, 0] != 0.0:
        raise DemoError(f"{path}: line 2: time must start at 0 s, got {table[0, 0]}")
    bad = np.flatnonzero(np.diff(table[:, 0]) <= 0)
    if bad.size:
        raise DemoError(f"{path}: line {bad[0] + 3}: time must increase strictly")
    norm = np.linalg.norm(table[:, 4:8], axis=1)
    bad = np.flatnonzero(np.abs(norm - 1) > UNIT_TOLERANCE)
    if bad.size:
        raise DemoError(f"{path}: line {bad[0] + 2}: quaternion norm {norm[bad[0]]:.6g}, "
                        f"expected a unit quaternion (w,x,y,z)")


def load_folder(folder: str | Path) -> list[Trajectory]:
    """Read every *.csv demonstration in `folder`, sorted by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DemoError(f"{folder}: not a folder of demonstrations")
    files = sorted(folder.glob("*.csv"))
    if len(files) < 2:
        raise DemoError(f"{folder}: {len(files)} demonstration files (*.csv), at least 2 needed")
    mouths = load_mouths(folder / MOUTHS, [f.name for f in files])
    return [dataclasses.replace(load(f), mouth=mouths.get(f.name)) for f in files]


MOUTHS = "mouths.toml"


def save_mouths(trajectories: list[Trajectory], path: str | Path) -> Path:
    """Write the mouths of `trajectories` (those that have one) as a mouths.toml file."""
    lines = ["# The person's mouth (m, base frame) in each demonstration"]
    lines += [f'"{d.source}" = [{", ".join(f"{v:.17g}" for v in d.mouth)}]'
              for d in trajectories if d.mouth is not None]
    with outputs.writing(path, what="mouths file") as partial:
        partial.write_text("\n".join(lines) + "\n")
    return Path(path)


def load_mouths(path: Path, files: list[str]) -> dict[str, np.ndarray]:
    """File name -> mouth (3,) from a mouths.toml (none if it is not there)."""
    if not path.exists():
        return {}
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise DemoError(f"{path}: cannot read: {exc}") from None
    out = {}
    for name, value in data.items():
        if name not in files:
            raise DemoError(f"{path}: {name!r}: no such demonstration file beside it")
        if not (isinstance(value, list) and len(value) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
                and np.all(np.isfinite(value))):
            raise DemoError(f"{path}: {name!r}: expected the mouth as 3 finite numbers (m)")
        out[name] = np.array(value, float)
    return out
