"""The plant FMU's variables: one table that makes both modelDescription.xml files and the C
table in plant/fmu_src/generated/plant_contract.h (plant/codegen.py), as the controller's
contract does (vic.controller.contract).

All are Float64, held in the C instance in one array at the offsets the header gives. Value
references: FMI 3 gives each variable (an array) one, its index + 1 (0 is `time`); FMI 2 gives
each scalar element its own, its offset. The same binary also answers FMI 3 value references
SCALAR_BASE + offset, one per element: the FMI 3 model description with scalar variables
(`q[1]`..`q[N]`, for SSP 1.0, which cannot wire arrays) names those.
"""

from __future__ import annotations

import functools
import hashlib
import uuid

from vic.controller.contract import Var
from vic.model.robot import GRAVITY

SCALAR_BASE = 1_000_000  # FMI 3 value reference of element 0 in the scalar interface
STOP_STIFFNESS = 1e4  # N m/rad: 1 mrad past a limit holds 10 N m
STOP_DAMPING = 50.0  # N m s/rad
INTERNAL_STEP = 1e-3  # s, as the PyBullet plant's step


def variables(robot=None) -> tuple[Var, ...]:
    """The plant FMU's variables for `robot` (default the WAM), in value-reference order;
    the start configuration's start is the robot's ready pose."""
    if robot is None:
        from vic.model.robots import WAM as robot
    return _table(tuple(float(q) for q in robot.ready))


@functools.cache
def _table(ready: tuple[float, ...]) -> tuple[Var, ...]:
    n = len(ready)
    return (
        Var("q0", "Float64", "parameter", ready, "start configuration (at rest)", "rad", n),
        Var("damping", "Float64", "parameter", 0.0, "viscous joint damping", "N.m.s/rad", n, 0.0),
        Var("gravity", "Float64", "parameter", GRAVITY, "gravity's acceleration, base frame",
            "m/s2", 3),
        Var("internal_step", "Float64", "parameter", INTERNAL_STEP,
            "longest integration sub-step of a communication step", "s", 1, 1e-7),
        Var("stop_stiffness", "Float64", "parameter", STOP_STIFFNESS,
            "joint-limit stops: spring beyond a limit", "N.m/rad", 1, 0.0),
        Var("stop_damping", "Float64", "parameter", STOP_DAMPING,
            "joint-limit stops: damper beyond a limit", "N.m.s/rad", 1, 0.0),
        Var("tau", "Float64", "input", 0.0, "joint torque command (clipped at the peak torques)",
            "N.m", n),
        Var("force", "Float64", "input", 0.0, "external force at the TCP, base frame", "N", 3),
        Var("moment", "Float64", "input", 0.0, "external moment at the TCP, base frame", "N.m", 3),
        Var("q", "Float64", "output", None, "joint angles", "rad", n),
        Var("dq", "Float64", "output", None, "joint velocities", "rad/s", n),
        Var("tcp_position", "Float64", "output", None, "TCP position, base frame", "m", 3),
        Var("tcp_quaternion", "Float64", "output", None,
            "TCP orientation, base frame, (w, x, y, z)", "", 4),
    )


@functools.cache
def offsets(n: int) -> dict[str, int]:
    """Offset of each variable in the instance's real array (n joints)."""
    out, used = {}, 0
    for v in _table((0.0,) * n):
        out[v.name] = used
        used += v.count
    return out


def size(n: int) -> int:
    """The real array's length (n joints)."""
    return sum(v.count for v in _table((0.0,) * n))


def token(robot=None) -> str:
    """Instantiation token (FMI 3) and GUID (FMI 2): a hash of the interface and the robot's
    name, so the binary and the model description always agree."""
    if robot is None:
        from vic.model.robots import WAM as robot
    digest = hashlib.sha256(f"plant {robot.name} {variables(robot)!r}".encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"


def fmi3_value_reference(index: int) -> int:
    return index + 1  # 0 is the independent variable `time`


def c_table(robot) -> list[str]:
    """The lines of plant_contract.h that declare the variables."""
    n = len(robot.ready)
    off = offsets(n)
    lines = [f'#define PLANT_TOKEN "{token(robot)}"', f"#define PLANT_SCALAR_BASE {SCALAR_BASE}u",
             ""]
    for v in variables(robot):
        lines.append(f"#define R_{v.name.upper()} {off[v.name]}"
                     + (f"  /* {v.name}[{v.count}] */" if v.count > 1 else ""))
    lines += ["", f"#define PLANT_N_REAL {size(n)}", "",
              "/* VarInfo (fmu_common.h), all Float64; min: the lowest value the FMU takes */",
              f"#define PLANT_N_VARIABLES {len(variables(robot))}",
              "static const VarInfo VARIABLES[PLANT_N_VARIABLES] = {"]
    for k, v in enumerate(variables(robot)):
        low = "-INFINITY" if v.min is None else repr(float(v.min))
        lines.append(f"    {{{fmi3_value_reference(k)}, T_FLOAT64, {off[v.name]}, {v.count}, "
                     f'C_{v.causality.upper()}, "{v.name}", {low}, INFINITY}},')
    starts = [repr(float(x)) for v in variables(robot) for x in (v.starts() or [0.0] * v.count)]
    lines += ["};", "", f"static const double START_R[PLANT_N_REAL] = {{{', '.join(starts)}}};"]
    return lines
