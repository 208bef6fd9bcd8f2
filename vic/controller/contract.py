"""The contract between the controller's Python and its C: everything both sides must agree
on, written once here and generated into fmu_src/generated/contract.h by `vic-run codegen`
(no such number is typed in fmu_src/*.c; a test checks).

- the FMU's variables (`variables()`): one table that also makes both modelDescription.xml
  files. Values live in the C instance in one array per type (r: Float64, i: Int32, b:
  Boolean) at the offsets the header gives; the schedule path is the one String. FMI 3 gives
  each variable (array or scalar) one value reference; FMI 2 gives each scalar element its
  own, numbered per type by its offset;
- the obstacle count and the fields of an obstacle (a column of the law's obstacle matrix);
- the torque law's inputs, outputs and parameter vector (vic/controller/law.py);
- the schedule file's sample columns and its `online` block (vic/learning/schedule.py writes
  them, fmu_src/schedule.c reads them).
"""

from __future__ import annotations

import functools
import hashlib
import math
import uuid
from dataclasses import dataclass

from vic.controller.gains import GAINS, parameter_starts

N_JOINTS = 7  # the WAM's; a robot's own count is len(robot.joint_names) (variables(robot))
MODES = ("gravity compensation", "Cartesian impedance", "latent-space impedance")  # by number
N_OBSTACLES = 8  # obstacle inputs of the FMU; unused ones stay inactive
# While no obstacle beyond the first FEW_OBSTACLES slots is active, the mode-2 step runs a
# law of that many slots (vic_law2_few: the same numbers, a quarter fewer operations)
FEW_OBSTACLES = 2
# An obstacle, as FMU inputs obstacle.NAME[N_OBSTACLES] and as a column of the law's
# (len(OBSTACLE_FIELDS), N_OBSTACLES) matrix: name, FMU type, start, description, unit.
OBSTACLE_FIELDS = (
    ("x", "Float64", 0.0, "obstacle centre", "m"),
    ("y", "Float64", 0.0, "obstacle centre", "m"),
    ("z", "Float64", 0.0, "obstacle centre", "m"),
    ("radius", "Float64", 0.05, "obstacle safety radius", "m"),
    ("active", "Boolean", False, "obstacle present", ""),
)

# The torque law (vic/controller/law.py): its inputs and outputs in order, and the FMU
# parameters that make up its parameter vector, in order.
# kmin: the constant part K_min of K_P (position, orientation; the energy tank's split);
# valve: the share of the variable part K_P - K_min in use (1 without the tank); escape_last: the
# obstacles' escape directions of the last step (3 x N_OBSTACLES, zero before the first);
# arm_activation: the whole-arm avoidance's largest activation of the last step (0 without it).
LAW_INPUTS = ("q", "dq", "ref_pos", "ref_quat", "ref_vel", "kp", "kd", "projector", "obstacles",
              "params", "kmin", "valve", "escape_last", "arm_activation")
# port_power: the power the variable part puts into the robot; damper_power: the power the
# task damper dissipates (what the tank may store); escape: this step's escape directions;
# jacobian: J (6, N) in modes 1 and 2 (for the whole-arm avoidance; zeros in mode 0).
LAW_OUTPUTS = ("tau", "wrench", "tau_null", "lambda", "alpha", "ee_pos", "ee_quat", "error",
               "port_power", "damper_power", "escape", "jacobian")
LAW_PARAMS = ("null_stiffness_pos", "null_stiffness_arm", "null_stiffness_ori", "null_damping_pos",
              "null_damping_ori",
              "k_avoid", "avoid_distance", "wrist_damping", "self_motion_damping", "avoid_escape",
              "self_motion_decay")
# Whole-arm avoidance: one obstacle's push (law.arm_push), called per active obstacle: its
# inputs (obstacle: one column of the law's obstacle matrix) and outputs (the closest
# capsule's clearance, m, and index; the largest of the capsules' activations, Eq. 22).
ARM_INPUTS = ("q", "dq", "projector", "obstacle", "params", "escape")
ARM_OUTPUTS = ("tau", "distance", "part", "activation")
KEEP_INPUTS = ("jacobian", "projector", "tau")  # the pushes' sum kept out of the task (arm_keep)
KEEP_DIRECTION_INPUTS = ("q", "projector", "tau", "seed", "dtau")  # and its directions
# the FMU parameters of its params, in order
ARM_PARAMS = ("k_avoid_arm", "avoid_distance_arm", "glass_radius", "glass_height", "glass_offset",
              "glass_axis_x", "glass_axis_y", "glass_axis_z")
NULL_SPACES = ("kinematic", "dynamic")  # the parameter null_space, by number
PASSIVITY = ("none", "energy tank")  # the parameter passivity, by number
# The C2 smoothstep 10 s^3 - 15 s^4 + 6 s^5 (the lambda of Eq. 22, the escape's weight, the
# tank's valves): its coefficients of s^3, s^4, s^5.
SMOOTHSTEP = (10.0, -15.0, 6.0)
# The mouth's filter (docs/fmu.md): omega mouth_blend, at which a critically damped filter's
# step response is within 1 % of the step, (1 + x) e^-x = 0.01
MOUTH_SETTLE = 6.638352067993812

# The schedule file: each sample is a line of these columns (name, shape; matrices
# row-major), and the `online` line holds these numbers (Eqs. 12-13 recomputed in the FMU:
# the precision ranges of the position and orientation covariance blocks, and the damping
# design: mass kg, inertia kg m^2, damping ratio).
SCHEDULE_COLUMNS = (("t", ()), ("ref_pos", (3,)), ("ref_quat", (4,)), ("ref_vel", (6,)),
                    ("kp", (6, 6)), ("kd", (6, 6)), ("cov_pos", (3, 3)), ("cov_ori", (3, 3)),
                    ("mouth_gain", (3, 3)), ("mouth_gain_rate", (3, 3)))
SCHEDULE_WIDTH = sum(math.prod(shape) for _, shape in SCHEDULE_COLUMNS)
SCHEDULE_ONLINE = ("lambda_pos_min", "lambda_pos_max", "lambda_ori_min", "lambda_ori_max",
                   "mass", "inertia", "zeta", "mouth_x", "mouth_y", "mouth_z")
SCHEDULE_HEADER_LINES = 7  # lines before the first sample
SCHEDULE_VERSION = 2  # 2: the mouth's gains and the mouth conditioned on (vic.learning.schedule)


@dataclass(frozen=True)
class Var:
    name: str  # FMI 3 name (an array for count > 1)
    type: str  # "Float64", "Int32", "Boolean" or "String"
    causality: str  # "parameter", "input" or "output"
    start: tuple | float | int | bool | str | None
    description: str
    unit: str = ""
    count: int = 1
    min: int | float | None = None  # the range: an Int32's is checked by the FMU when it is
    max: int | float | None = None  # set; a Float64's is the model description's and a scenario's

    @property
    def variability(self) -> str:
        if self.causality == "parameter":
            return "fixed"
        return "discrete" if self.type in ("Boolean", "Int32") else "continuous"

    def starts(self) -> list:
        if self.start is None:
            return []
        return list(self.start) if isinstance(self.start, tuple) else [self.start] * self.count

    def fmi2_names(self) -> list[str]:
        if self.count == 1:
            return [self.name]
        if self.name.startswith("obstacle."):
            return [f"obstacle[{k}].{self.name[9:]}" for k in range(1, self.count + 1)]
        return [f"{self.name}[{k}]" for k in range(1, self.count + 1)]


def variables(robot=None) -> tuple[Var, ...]:
    """The FMU's variables, in value-reference order, for `robot` (a vic.model.robots.Robot;
    default the WAM): its joints and, as the torque limits' start, its URDF's efforts."""
    if robot is None:
        from vic.model.robots import WAM as robot
    return _table(tuple(float(t) for t in robot.torque_limits),
                  tuple(sorted(parameter_starts(robot).items())))


@functools.cache
def _table(peak_torque: tuple[float, ...], gains: tuple = ()) -> tuple[Var, ...]:
    """The variables of a robot with these torque limits (one per joint) and gains
    ((name, start) of vic.controller.gains.GAINS; the WAM's where not given)."""
    n = len(peak_torque)
    g = {name: value for name, (value, _) in GAINS.items()} | dict(gains)
    return (
        # parameters
        Var("mode", "Int32", "parameter", 1, "0 gravity compensation, 1 Cartesian impedance, 2 latent",
            min=0, max=len(MODES) - 1),
        Var("online_stiffness", "Boolean", "parameter", False,
            "compute K_P and K_D every step from the covariance (Eqs. 12-13)"),
        Var("time_scaling", "Boolean", "parameter", True, "slow the phase with the error (Eq. 14)"),
        Var("k_pos_min", "Float64", "parameter", g["k_pos_min"], "position stiffness range (online)", "N/m"),
        Var("k_pos_max", "Float64", "parameter", g["k_pos_max"], "position stiffness range (online)", "N/m"),
        Var("k_ori_min", "Float64", "parameter", g["k_ori_min"], "orientation stiffness range (online)", "N.m/rad"),
        Var("k_ori_max", "Float64", "parameter", g["k_ori_max"], "orientation stiffness range (online)", "N.m/rad"),
        Var("null_stiffness_pos", "Float64", "parameter", g["null_stiffness_pos"],
            "latent null-space stiffness, position (Eq. 20)", "N/m"),
        Var("null_stiffness_arm", "Float64", "parameter", g["null_stiffness_arm"],
            "latent null-space stiffness, position, while the whole-arm avoidance acts "
            "(blended by its activation)", "N/m"),
        Var("null_stiffness_ori", "Float64", "parameter", g["null_stiffness_ori"],
            "latent null-space stiffness, orientation (Eq. 20)", "N.m/rad"),
        Var("null_damping_pos", "Float64", "parameter", g["null_damping_pos"],
            "latent null-space damping, position (added to Eq. 20)", "N.s/m"),
        Var("null_damping_ori", "Float64", "parameter", g["null_damping_ori"],
            "latent null-space damping, orientation (added to Eq. 20)", "N.m.s/rad"),
        Var("k_avoid", "Float64", "parameter", g["k_avoid"], "obstacle repulsion force (Eq. 21)", "N"),
        Var("avoid_distance", "Float64", "parameter", 0.05,
            "avoidance starts this far from an obstacle's surface (Eq. 22)", "m"),
        Var("wrist_damping", "Float64", "parameter", 0.02, "gain of the wrist term (Eq. 10)",
            "N.m.s/rad"),
        Var("self_motion_damping", "Float64", "parameter", 0.05, "joint damping in the null space of J",
            "N.m.s/rad"),
        Var("self_motion_decay", "Float64", "parameter", 10.0,
            "the self-motion's decay rate: a joint damping of this times diag M(ready), in the "
            "null space of J (0: none, the paper's)", "1/s", min=0.0),
        Var("error_scale", "Float64", "parameter", 0.02,
            "position error that halves the phase rate (Eq. 14)", "m"),
        Var("torque_limit", "Float64", "parameter", peak_torque, "torque saturation", "N.m", n),
        Var("torque_rate_limit", "Float64", "parameter", 5000.0, "torque rate limit", "N.m/s"),
        Var("null_space", "Int32", "parameter", 0,
            "null-space projector: 0 kinematic (Eq. 3), 1 dynamically consistent", min=0,
            max=len(NULL_SPACES) - 1),
        Var("avoid_escape", "Boolean", "parameter", True,
            "steer the repulsion into the null space when it points along the task (mode 2)"),
        Var("avoid_arm", "Boolean", "parameter", True,
            "repel every link from the obstacles, kept out of the task (modes 1 and 2)"),
        Var("k_avoid_arm", "Float64", "parameter", g["k_avoid_arm"],
            "repulsion of each link from an obstacle (whole-arm avoidance)", "N"),
        Var("avoid_distance_arm", "Float64", "parameter", 0.02,
            "a link's avoidance starts this far from an obstacle's surface", "m"),
        Var("glass_radius", "Float64", "parameter", 0.0,
            "a glass held along the tool's z axis, avoided as a link (0: none)", "m"),
        Var("glass_height", "Float64", "parameter", 0.11, "the held glass's height", "m"),
        Var("glass_offset", "Float64", "parameter", 0.05,
            "the held glass's centre along the tool's z axis", "m"),
        *(Var(f"glass_axis_{axis}", "Float64", "parameter", float(axis == "z"),
              f"the held glass's axis in the tool frame, {axis} (a unit vector with the others)",
              min=-1.0, max=1.0)
          for axis in "xyz"),
        Var("passivity", "Int32", "parameter", 0, "0 none, 1 energy tank for the varying K_P",
            min=0, max=len(PASSIVITY) - 1),
        Var("tank_initial", "Float64", "parameter", 0.5, "energy tank: initial energy", "J"),
        Var("tank_min", "Float64", "parameter", 0.1, "energy tank: lowest energy", "J"),
        Var("mouth_blend", "Float64", "parameter", 0.5,
            "the reference follows the mouth input within 1 % of a step after this time "
            "(0: at once)", "s", min=0.0),
        Var("tank_max", "Float64", "parameter", 1.0, "energy tank: storing stops here", "J"),
        Var("tank_valve", "Float64", "parameter", 0.1,
            "energy tank: the valves open over this band inside the limits", "J"),
        Var("schedule", "String", "parameter", "",
            "schedule file; empty: resources/schedule.vics of the FMU"),
        # inputs
        Var("q", "Float64", "input", 0.0, "joint positions", "rad", n),
        Var("dq", "Float64", "input", 0.0, "joint velocities", "rad/s", n),
        Var("pause", "Boolean", "input", False, "hold the phase (Eq. 14)"),
        *(Var(f"obstacle.{name}", kind, "input", start, text, unit, N_OBSTACLES)
          for name, kind, start, text, unit in OBSTACLE_FIELDS),
        *(Var(f"mouth.{axis}", "Float64", "input", 0.0,
              "the person's mouth, base frame: the reference re-conditioned on it", "m")
          for axis in "xyz"),
        Var("mouth.active", "Boolean", "input", False,
            "follow mouth.x, .y, .z (else the schedule's own mouth)"),
        # outputs
        Var("tau", "Float64", "output", None, "joint torques after saturation", "N.m", n),
        Var("ee_pos", "Float64", "output", None, "TCP position", "m", 3),
        Var("ee_quat", "Float64", "output", None, "TCP quaternion (w, x, y, z)", "", 4),
        Var("ref_pos", "Float64", "output", None, "reference position", "m", 3),
        Var("ref_quat", "Float64", "output", None, "reference quaternion (w, x, y, z)", "", 4),
        # force then moment: together the law's wrench output (6,)
        Var("force", "Float64", "output", None, "Cartesian force at the TCP, base frame", "N", 3),
        Var("moment", "Float64", "output", None, "Cartesian moment at the TCP, base frame",
            "N.m", 3),
        Var("tau_null", "Float64", "output", None, "joint-space null-space torque", "N.m", n),
        Var("phase", "Float64", "output", None, "reference time t_k (Eq. 14)", "s"),
        Var("stiffness_pos", "Float64", "output", None, "K_P in use, position block, row-major",
            "N/m", 9),
        Var("stiffness_ori", "Float64", "output", None, "K_P in use, orientation block, row-major",
            "N.m/rad", 9),
        Var("lambda", "Float64", "output", None, "obstacle activation (Eq. 22)", "", N_OBSTACLES),
        Var("alpha", "Float64", "output", None, "obstacle deactivation (Eq. 24)", "", N_OBSTACLES),
        Var("arm_distance", "Float64", "output", None,
            "per active obstacle, with avoid_arm: the closest link capsule's clearance (else 1000)",
            "m", N_OBSTACLES),
        Var("arm_part", "Float64", "output", None,
            "per active obstacle, with avoid_arm: that capsule's index (else -1)", "",
            N_OBSTACLES),
        Var("tank_energy", "Float64", "output", None, "energy in the tank (passivity 1)", "J"),
        Var("port_power", "Float64", "output", None,
            "power the variable part of K_P puts into the robot", "W"),
        Var("saturated", "Boolean", "output", None, "a torque or torque-rate limit acted"),
    )


TYPE_ARRAY = {"Float64": "r", "Int32": "i", "Boolean": "b", "String": "s"}


def _layout(n: int) -> tuple[Var, ...]:
    """The variables of any robot of n joints: names, types and counts (not starts)."""
    return _table((0.0,) * n)


@functools.cache
def by_name(n: int = N_JOINTS) -> dict[str, Var]:
    """The variables of an FMU for n joints, by name."""
    return {v.name: v for v in _layout(n)}


@functools.cache
def offsets(n: int = N_JOINTS) -> dict[str, int]:
    """Offset of each variable in its type's value array (n joints)."""
    out, used = {}, {}
    for v in _layout(n):
        out[v.name] = used.get(v.type, 0)
        used[v.type] = out[v.name] + v.count
    return out


def outputs(kind: str = "Float64", n: int = N_JOINTS) -> tuple[Var, ...]:
    """The FMU's outputs of one type, in order (contiguous in their value array; n joints)."""
    return tuple(v for v in _layout(n) if v.causality == "output" and v.type == kind)


def token(robot=None) -> str:
    """Instantiation token (FMI 3) and GUID (FMI 2): a hash of the interface (the robot's
    included), so the binary and the model description always agree and no scenario or
    schedule enters it."""
    digest = hashlib.sha256(repr(variables(robot)).encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"


def fmi3_value_reference(index: int) -> int:
    return index + 1  # 0 is the independent variable `time`


# FMI 3 value references of the scalar interface (export's `scalar`, for SSP 1.0): one per
# element, the type's base + the element's offset in its value array
SCALAR_BASE = {"Float64": 1_000_000, "Int32": 2_000_000, "Boolean": 3_000_000,
               "String": 4_000_000}


def fmi3_scalar_value_reference(v: Var, element: int, n: int = N_JOINTS) -> int:
    """The scalar interface's value reference of element `element` of variable v (n joints)."""
    return SCALAR_BASE[v.type] + offsets(n)[v.name] + element


def _c_name(name: str) -> str:
    return name.replace(".", "_").upper()


def _enum(prefix: str, names) -> list[str]:
    return [f"#define {prefix}_{_c_name(n)} {k}" for k, n in enumerate(names)]


def _int_range(v: Var) -> str:
    """The C table's min, max: an Int32's range, which the FMU checks (0, 0 for others)."""
    return f"{v.min}, {v.max}" if v.type == "Int32" and v.min is not None else "0, 0"


def _c_variables(robot) -> list[str]:
    off = offsets(len(robot.joint_names))
    sizes = {t: 0 for t in TYPE_ARRAY}
    for v in variables(robot):
        sizes[v.type] += v.count
    lines = [f'#define VIC_TOKEN "{token(robot)}"',
             "/* FMI 3 value references of the scalar interface: a type's base + offset */",
             *(f"#define SCALAR_BASE_{kind.upper()} {base}u" for kind, base in SCALAR_BASE.items()),
             ""]
    for v in variables(robot):
        define = f"#define {TYPE_ARRAY[v.type].upper()}_{_c_name(v.name)} {off[v.name]}"
        lines.append(define + (f"  /* {v.name}[{v.count}] */" if v.count > 1 else ""))
    lines += ["", f"#define N_REAL {sizes['Float64']}", f"#define N_INTEGER {sizes['Int32']}",
              f"#define N_BOOLEAN {sizes['Boolean']}", "",
              "/* VarInfo (fmu_common.h); min, max: an Int32's range, which the FMU checks */",
              f"#define N_VARIABLES {len(variables(robot))}",
              "static const VarInfo VARIABLES[N_VARIABLES] = {"]
    for k, v in enumerate(variables(robot)):
        lines.append(f"    {{{fmi3_value_reference(k)}, T_{v.type.upper()}, {off[v.name]}, "
                     f"{v.count}, C_{v.causality.upper()}, \"{v.name}\", {_int_range(v)}}},")
    lines += ["};", ""]
    for kind, ctype in (("Float64", "double"), ("Int32", "int"), ("Boolean", "bool")):
        starts = []
        for v in variables(robot):
            if v.type == kind:
                vals = v.starts() or [False if kind == "Boolean" else 0] * v.count
                starts += [str(x).lower() if kind == "Boolean" else repr(float(x)) if
                           kind == "Float64" else str(int(x)) for x in vals]
        lines.append(f"static const {ctype} START_{TYPE_ARRAY[kind].upper()}[] = "
                     f"{{{', '.join(starts)}}};")
    return lines


def _c_law() -> list[str]:
    kinds = by_name()  # the law's parameters are scalars: any joint count gives the offsets
    params = ", ".join(f"{{'{TYPE_ARRAY[kinds[name].type]}', "
                       f"{TYPE_ARRAY[kinds[name].type].upper()}_{_c_name(name)}}}"
                       for name in LAW_PARAMS)
    return ["/* The torque law's arguments and results, in order (vic/controller/law.py), and",
            " * the offsets of its parameter vector in the real array. */",
            f"#define LAW_ARGS {len(LAW_INPUTS)}", *_enum("LAW_ARG", LAW_INPUTS),
            f"#define LAW_RESULTS {len(LAW_OUTPUTS)}", *_enum("LAW_RES", LAW_OUTPUTS),
            f"#define N_LAW_PARAMS {len(LAW_PARAMS)}",
            "/* a law parameter: its array ('r' or 'b') and offset */",
            "typedef struct { char array; unsigned offset; } LawParam;",
            f"static const LawParam LAW_PARAMS[N_LAW_PARAMS] = {{{params}}};",
            "/* Whole-arm avoidance (law.py): one obstacle's push (arm_push), arguments and",
            " * results; the pushes' sum kept out of the task (arm_keep), its arguments. */",
            f"#define ARM_ARGS {len(ARM_INPUTS)}", *_enum("ARM_ARG", ARM_INPUTS),
            f"#define ARM_RESULTS {len(ARM_OUTPUTS)}", *_enum("ARM_RES", ARM_OUTPUTS),
            f"#define KEEP_ARGS {len(KEEP_INPUTS)}", *_enum("KEEP_ARG", KEEP_INPUTS),
            f"#define KEEP_FWD_ARGS {len(KEEP_DIRECTION_INPUTS)}",
            *_enum("KEEP_FWD_ARG", KEEP_DIRECTION_INPUTS),
            f"#define N_ARM_PARAMS {len(ARM_PARAMS)}",
            "static const unsigned ARM_PARAMS[N_ARM_PARAMS] = {"
            + ", ".join(f"R_{_c_name(name)}" for name in ARM_PARAMS) + "};"]


def _c_schedule() -> list[str]:
    lines = ["/* A schedule sample: the columns of a sample line, as a struct and as an X-macro",
             " * X(name, first column, count) over them. */", "typedef struct {"]
    columns, start = [], 0
    for name, shape in SCHEDULE_COLUMNS:
        size = math.prod(shape)
        lines.append(f"    double {name}" + (f"[{size}];" if shape else ";")
                     + (f"  /* {'x'.join(map(str, shape))}, row-major */" if len(shape) > 1 else ""))
        columns.append(f"X({name}, {start}, {size})")
        start += size
    lines += ["} Sample;", f"#define SCHEDULE_WIDTH {SCHEDULE_WIDTH}",
              f"#define SCHEDULE_COLUMNS(X) {' '.join(columns)}",
              f"#define SCHEDULE_HEADER_LINES {SCHEDULE_HEADER_LINES}",
              f"#define SCHEDULE_VERSION {SCHEDULE_VERSION}", "",
              "/* The schedule's `online` line, as a struct and as an X-macro X(name). */",
              "typedef struct {", *(f"    double {name};" for name in SCHEDULE_ONLINE),
              "} Online;", f"#define N_ONLINE {len(SCHEDULE_ONLINE)}",
              f"#define SCHEDULE_ONLINE(X) {' '.join(f'X({n})' for n in SCHEDULE_ONLINE)}"]
    return lines


def c_header(robot=None) -> str:
    """fmu_src/generated/contract.h (for `robot`, default the WAM)."""
    if robot is None:
        from vic.model.robots import WAM as robot
    obstacle = [name for name, *_ in OBSTACLE_FIELDS]
    lines = ["/* Generated from vic/controller/contract.py by `vic-run codegen`; do not edit. */",
             "#ifndef VIC_CONTRACT_H", "#define VIC_CONTRACT_H", "", "#include <stdbool.h>", "",
             '#include "fmu_common.h"', "",
             f"#define N_JOINTS {len(robot.joint_names)}", f"#define N_MODES {len(MODES)}", "#define N_TWIST (2 * 3)  /* linear over angular */",
             f"#define N_OBSTACLES {N_OBSTACLES}", f"#define FEW_OBSTACLES {FEW_OBSTACLES}",
             "/* the C2 smoothstep's coefficients of s^3, s^4, s^5 (law.py) */",
             *(f"#define SMOOTHSTEP_{k + 3} {c!r}" for k, c in enumerate(SMOOTHSTEP)),
             f"#define MOUTH_SETTLE {MOUTH_SETTLE!r}",
             "/* An obstacle: a column of the law's obstacle matrix. */",
             f"#define OBSTACLE_ROW {len(obstacle)}", *_enum("OBSTACLE", obstacle), "",
             *_c_variables(robot), "", *_c_law(), "", *_c_schedule(), "", "#endif", ""]
    return "\n".join(lines)
