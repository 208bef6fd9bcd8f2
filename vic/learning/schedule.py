"""The stiffness schedule: what the controller needs at each sample time (docs/learning.md).

A text file, so that the FMU's C reads it with scanf and a person can read it too:

    vic-schedule 2
    meta {"r": 3, ...}                         one line of JSON: everything that is not numbers per sample
    omega 6 R <6 R numbers, row-major>
    omega_pinv R 6 <R 6 numbers, row-major>
    online LP_MIN LP_MAX LO_MIN LO_MAX MASS INERTIA ZETA MOUTH_X MOUTH_Y MOUTH_Z
    columns t ref_pos:3 ref_quat:4 ref_vel:6 kp:36 kd:36 cov_pos:9 cov_ori:9 mouth_gain:9 mouth_gain_rate:9
    samples P
    <P lines of 122 numbers>

Units: s, m, (w, x, y, z), m/s and rad/s (base frame), N/m and Nm/rad, N s/m and Nm s/rad,
m^2 and rad^2. Matrices are row-major. The `online` line holds what a controller needs to
recompute K_P and K_D from the covariance blocks (Eqs. 12-13): the precision ranges
[lambda_min, lambda_max] of the position and orientation blocks over the trajectory, and
the damping design (mass kg, inertia kg m^2, damping ratio), and the mouth (m) the reference
was conditioned on. mouth_gain G(t) (3 x 3) and mouth_gain_rate dG/dt (1/s, at the mean
duration) move the reference to another mouth m: ref_pos + G (m - mouth), exact Gaussian
conditioning since the conditioned mean is affine in the mouth (vic.learning.conditioning);
both are 0 in a schedule that was not conditioned. Numbers are written with 17 significant
digits, so a schedule reads back bit for bit.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vic import outputs
from vic.controller.contract import SCHEDULE_COLUMNS as COLUMNS
from vic.controller.contract import SCHEDULE_HEADER_LINES, SCHEDULE_ONLINE, SCHEDULE_VERSION
from vic.controller.contract import SCHEDULE_WIDTH as WIDTH
from vic.errors import InputError
from vic.learning.options import FitOptions
from vic.learning.stiffness import damping

MAGIC, VERSION = "vic-schedule", SCHEDULE_VERSION


class ScheduleError(InputError):
    """A schedule file that cannot be used; the message names the file, line and reason."""


@dataclass
class Schedule:
    t: np.ndarray  # (P,) s
    ref_pos: np.ndarray  # (P, 3)
    ref_quat: np.ndarray  # (P, 4)
    ref_vel: np.ndarray  # (P, 6) linear over angular, base frame
    kp: np.ndarray  # (P, 6, 6) block diagonal (Eq. 11)
    kd: np.ndarray  # (P, 6, 6)
    cov_pos: np.ndarray  # (P, 3, 3) position block of Sigma_t
    cov_ori: np.ndarray  # (P, 3, 3) geometric orientation block, base frame (Eqs. 29-31)
    mouth_gain: np.ndarray  # (P, 3, 3) d ref_pos / d mouth (0: not conditioned)
    mouth_gain_rate: np.ndarray  # (P, 3, 3) 1/s, its time derivative at the mean duration
    omega: np.ndarray  # (6, r), Cartesian (position, rotation) coordinates
    omega_pinv: np.ndarray  # (r, 6)
    online: np.ndarray  # (10,) SCHEDULE_ONLINE: lambda ranges, mass, inertia, zeta, mouth (m)
    meta: dict = field(default_factory=dict)

    @property
    def r(self) -> int:
        return self.omega.shape[1]


def _numbers(values) -> str:
    return " ".join(f"{v:.17g}" for v in np.ravel(values))


def save(schedule: Schedule, path: str | Path, inputs=()) -> Path:
    """Write `schedule` to `path` (vic.outputs: never over one of `inputs`, a folder or a
    device; no partial file left)."""
    columns = " ".join(name + (f":{int(np.prod(s))}" if s else "") for name, s in COLUMNS)
    table = np.column_stack([getattr(schedule, name).reshape(len(schedule.t), -1)
                             for name, _ in COLUMNS])
    lines = [f"{MAGIC} {VERSION}", "meta " + json.dumps(schedule.meta, sort_keys=True),
             f"omega {schedule.omega.shape[0]} {schedule.omega.shape[1]} {_numbers(schedule.omega)}",
             f"omega_pinv {schedule.omega_pinv.shape[0]} {schedule.omega_pinv.shape[1]} "
             f"{_numbers(schedule.omega_pinv)}",
             f"online {_numbers(schedule.online)}",
             f"columns {columns}", f"samples {len(table)}"]
    lines += [_numbers(row) for row in table]
    with outputs.writing(path, inputs, what="schedule") as partial:
        partial.write_text("\n".join(lines) + "\n")
    return Path(path)


def _matrix(line: str, key: str, path: Path, n: int) -> np.ndarray:
    words = line.split()
    if not words or words[0] != key:
        raise ScheduleError(f"{path}: line {n}: expected '{key} ROWS COLS values...'")
    try:
        rows, cols = int(words[1]), int(words[2])
        values = np.array([float(v) for v in words[3:]])
    except (IndexError, ValueError):
        raise ScheduleError(f"{path}: line {n}: {key}: bad numbers") from None
    if values.size != rows * cols:
        raise ScheduleError(f"{path}: line {n}: {key}: {values.size} values for {rows}x{cols}")
    return values.reshape(rows, cols)


def load(path: str | Path) -> Schedule:
    """Read a schedule and check its version, shapes and gains."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ScheduleError(f"{path}: cannot read: {exc}") from None
    if len(lines) < 9 or lines[0].split()[:1] != [MAGIC]:
        raise ScheduleError(f"{path}: line 1: not a vic schedule (expected '{MAGIC} {VERSION}')")
    if lines[0].split()[1:] != [str(VERSION)]:
        raise ScheduleError(f"{path}: line 1: schedule version {' '.join(lines[0].split()[1:])}, "
                            f"this vic reads version {VERSION}: fit it again (vic-run fit)")
    if not lines[1].startswith("meta "):
        raise ScheduleError(f"{path}: line 2: expected 'meta {{json}}'")
    try:
        meta = json.loads(lines[1][5:])
    except json.JSONDecodeError as exc:
        raise ScheduleError(f"{path}: line 2: meta is not JSON: {exc}") from None
    omega = _matrix(lines[2], "omega", path, 3)
    omega_pinv = _matrix(lines[3], "omega_pinv", path, 4)
    if omega.shape[0] != 6 or omega_pinv.shape != omega.shape[::-1]:
        raise ScheduleError(f"{path}: lines 3-4: omega {omega.shape} and omega_pinv "
                            f"{omega_pinv.shape}, expected (6, r) and (r, 6)")
    words = lines[4].split()
    try:
        online = np.array([float(v) for v in words[1:]])
    except ValueError:
        online = np.array([])
    if words[:1] != ["online"] or online.shape != (len(SCHEDULE_ONLINE),):
        raise ScheduleError(f"{path}: line 5: expected 'online' and {len(SCHEDULE_ONLINE)} "
                            f"numbers ({' '.join(SCHEDULE_ONLINE)})")
    if np.any(online[:SCHEDULE_ONLINE.index("mouth_x")] <= 0):
        raise ScheduleError(f"{path}: line 5: the online values before the mouth must all be "
                            "> 0")
    words = lines[6].split()
    if len(words) != 2 or words[0] != "samples" or not words[1].isdigit():
        raise ScheduleError(f"{path}: line 7: expected 'samples COUNT'")
    samples = int(words[1])
    header = SCHEDULE_HEADER_LINES
    if len(lines) - header != samples:
        raise ScheduleError(f"{path}: {len(lines) - header} sample lines, 'samples' says "
                            f"{samples}")
    rows = []
    for n, line in enumerate(lines[header:], start=header + 1):
        try:
            rows.append([float(v) for v in line.split()])
        except ValueError:
            raise ScheduleError(f"{path}: line {n}: not a number") from None
        if len(rows[-1]) != WIDTH:
            raise ScheduleError(f"{path}: line {n}: {len(rows[-1])} numbers, expected {WIDTH}")
    table = np.array(rows)
    parts, start = {}, 0
    for name, shape in COLUMNS:
        size = int(np.prod(shape))
        parts[name] = table[:, start:start + size].reshape(samples, *shape)
        start += size
    schedule = Schedule(**parts, omega=omega, omega_pinv=omega_pinv, online=online, meta=meta)
    check(schedule, path)
    return schedule


def check(schedule: Schedule, path: str | Path = "schedule") -> None:
    """Raise ScheduleError unless times increase, quaternions are unit and K_P is SPD."""
    if len(schedule.t) < 2 or np.any(np.diff(schedule.t) <= 0):
        raise ScheduleError(f"{path}: sample times must increase strictly")
    if np.any(np.abs(np.linalg.norm(schedule.ref_quat, axis=1) - 1) > 1e-9):
        raise ScheduleError(f"{path}: reference quaternions must be unit")
    for name in ("kp", "kd"):
        k = getattr(schedule, name)
        if not np.allclose(k, np.swapaxes(k, 1, 2), atol=1e-9):
            raise ScheduleError(f"{path}: {name} must be symmetric")
        eig = np.linalg.eigvalsh(k)
        if eig.min() <= 0:
            row = int(np.argmin(eig.min(axis=1)))
            raise ScheduleError(f"{path}: {name} at t = {schedule.t[row]} s is not positive "
                                f"definite")


def hold(pos: np.ndarray, quat: np.ndarray, duration: float,
         design: FitOptions = FitOptions()) -> Schedule:
    """A schedule that holds one TCP pose (3,) m, (4,) w,x,y,z for `duration` s: what a
    mode-0 scenario without demonstrations carries (the FMU reads a schedule; in mode 0 it
    uses only its end time). The lowest stiffness and the damping design of the fit options
    `design` (the robot's: FitOptions.for_robot), unit covariances, the first
    three Cartesian directions as its latent space."""
    kp = np.zeros((2, 6, 6))
    kp[:, :3, :3] = design.position_range[0] * np.eye(3)
    kp[:, 3:, 3:] = design.orientation_range[0] * np.eye(3)
    kd = np.zeros_like(kp)
    kd[:, :3, :3] = damping(kp[:, :3, :3], design.mass, design.zeta)
    kd[:, 3:, 3:] = damping(kp[:, 3:, 3:], design.inertia, design.zeta)
    omega = np.eye(6)[:, :3]
    return Schedule(t=np.array([0.0, float(duration)]), ref_pos=np.tile(pos, (2, 1)),
                    ref_quat=np.tile(quat, (2, 1)), ref_vel=np.zeros((2, 6)), kp=kp, kd=kd,
                    cov_pos=np.tile(np.eye(3), (2, 1, 1)), cov_ori=np.tile(np.eye(3), (2, 1, 1)),
                    mouth_gain=np.zeros((2, 3, 3)), mouth_gain_rate=np.zeros((2, 3, 3)),
                    omega=omega, omega_pinv=omega.T,
                    online=np.array([1.0, 2.0, 1.0, 2.0, design.mass, design.inertia,
                                     design.zeta, 0.0, 0.0, 0.0]),
                    meta={"hold": True, "duration": float(duration), "r": 3})
