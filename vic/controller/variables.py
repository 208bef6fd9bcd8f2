"""The FMU's variables: one table that makes the C header and both modelDescription.xml files.

Values live in the C instance in one array per type (r: Float64, i: Int32, b: Boolean) at the
offsets the generated header gives; the schedule path is the one String. FMI 3 gives each
variable (array or scalar) one value reference; FMI 2 gives each scalar element its own,
numbered per type by its offset.
"""

from __future__ import annotations

import hashlib
import uuid
from dataclasses import dataclass

import plant
from vic.controller.law import N_OBSTACLES, PARAMS
from vic.model.urdf import read_chain

# The default torque limits are the URDF's peak torques (Barrett's).
PEAK_TORQUE = tuple(j.effort for j in read_chain(plant.URDF_PATH, plant.TOOL_LINK).revolute)


@dataclass(frozen=True)
class Var:
    name: str  # FMI 3 name (an array for count > 1)
    type: str  # "Float64", "Int32", "Boolean" or "String"
    causality: str  # "parameter", "input" or "output"
    start: tuple | float | int | bool | str | None
    description: str
    unit: str = ""
    count: int = 1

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


n = N_OBSTACLES
VARIABLES = (
    # parameters
    Var("mode", "Int32", "parameter", 1, "0 gravity compensation, 1 Cartesian impedance, 2 latent"),
    Var("online_stiffness", "Boolean", "parameter", False,
        "compute K_P and K_D every step from the covariance (Eqs. 12-13)"),
    Var("time_scaling", "Boolean", "parameter", True, "slow the phase with the error (Eq. 14)"),
    Var("k_pos_min", "Float64", "parameter", 150.0, "position stiffness range (online)", "N/m"),
    Var("k_pos_max", "Float64", "parameter", 1000.0, "position stiffness range (online)", "N/m"),
    Var("k_ori_min", "Float64", "parameter", 0.5, "orientation stiffness range (online)", "N.m/rad"),
    Var("k_ori_max", "Float64", "parameter", 6.0, "orientation stiffness range (online)", "N.m/rad"),
    Var("null_stiffness_pos", "Float64", "parameter", 100.0,
        "latent null-space stiffness, position (Eq. 20)", "N/m"),
    Var("null_stiffness_ori", "Float64", "parameter", 0.5,
        "latent null-space stiffness, orientation (Eq. 20)", "N.m/rad"),
    Var("null_damping_pos", "Float64", "parameter", 35.0,
        "latent null-space damping, position (added to Eq. 20)", "N.s/m"),
    Var("null_damping_ori", "Float64", "parameter", 0.03,
        "latent null-space damping, orientation (added to Eq. 20)", "N.m.s/rad"),
    Var("k_avoid", "Float64", "parameter", 5.0, "obstacle repulsion force (Eq. 21)", "N"),
    Var("avoid_distance", "Float64", "parameter", 0.05,
        "avoidance starts this far from an obstacle's surface (Eq. 22)", "m"),
    Var("wrist_damping", "Float64", "parameter", 0.02, "gain of the wrist term (Eq. 10)",
        "N.m.s/rad"),
    Var("self_motion_damping", "Float64", "parameter", 0.05, "joint damping in the null space of J",
        "N.m.s/rad"),
    Var("error_scale", "Float64", "parameter", 0.02,
        "position error that halves the phase rate (Eq. 14)", "m"),
    Var("torque_limit", "Float64", "parameter", PEAK_TORQUE, "torque saturation", "N.m", 7),
    Var("torque_rate_limit", "Float64", "parameter", 5000.0, "torque rate limit", "N.m/s"),
    Var("schedule", "String", "parameter", "",
        "schedule file; empty: resources/schedule.vics of the FMU"),
    # inputs
    Var("q", "Float64", "input", 0.0, "joint positions", "rad", 7),
    Var("dq", "Float64", "input", 0.0, "joint velocities", "rad/s", 7),
    Var("pause", "Boolean", "input", False, "hold the phase (Eq. 14)"),
    Var("obstacle.x", "Float64", "input", 0.0, "obstacle centre", "m", n),
    Var("obstacle.y", "Float64", "input", 0.0, "obstacle centre", "m", n),
    Var("obstacle.z", "Float64", "input", 0.0, "obstacle centre", "m", n),
    Var("obstacle.radius", "Float64", "input", 0.05, "obstacle safety radius", "m", n),
    Var("obstacle.active", "Boolean", "input", False, "obstacle present", count=n),
    # outputs
    Var("tau", "Float64", "output", None, "joint torques after saturation", "N.m", 7),
    Var("ee_pos", "Float64", "output", None, "TCP position", "m", 3),
    Var("ee_quat", "Float64", "output", None, "TCP quaternion (w, x, y, z)", "", 4),
    Var("ref_pos", "Float64", "output", None, "reference position", "m", 3),
    Var("ref_quat", "Float64", "output", None, "reference quaternion (w, x, y, z)", "", 4),
    Var("wrench", "Float64", "output", None, "Cartesian force and moment at the TCP", "", 6),
    Var("tau_null", "Float64", "output", None, "joint-space null-space torque", "N.m", 7),
    Var("phase", "Float64", "output", None, "reference time t_k (Eq. 14)", "s"),
    Var("stiffness_pos", "Float64", "output", None, "K_P position block, row-major", "N/m", 9),
    Var("stiffness_ori", "Float64", "output", None, "K_P orientation block, row-major",
        "N.m/rad", 9),
    Var("lambda", "Float64", "output", None, "obstacle activation (Eq. 22)", "", n),
    Var("alpha", "Float64", "output", None, "obstacle deactivation (Eq. 24)", "", n),
    Var("saturated", "Boolean", "output", None, "a torque or torque-rate limit acted"),
)

TYPE_ARRAY = {"Float64": "r", "Int32": "i", "Boolean": "b", "String": "s"}


def offsets() -> dict[str, int]:
    """Offset of each variable in its type's value array."""
    out, used = {}, {}
    for v in VARIABLES:
        out[v.name] = used.get(v.type, 0)
        used[v.type] = out[v.name] + v.count
    return out


def token() -> str:
    """Instantiation token (FMI 3) and GUID (FMI 2): a hash of the interface, so the binary
    and the model description always agree and no scenario or schedule enters it."""
    digest = hashlib.sha256(repr(VARIABLES).encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"


def fmi3_value_reference(index: int) -> int:
    return index + 1  # 0 is the independent variable `time`


def _c_name(name: str) -> str:
    return name.replace(".", "_").upper()


def c_header() -> str:
    """fmu_src/generated/variables.h."""
    off = offsets()
    sizes = {t: 0 for t in TYPE_ARRAY}
    for v in VARIABLES:
        sizes[v.type] += v.count
    lines = ["/* Generated by vic/controller/variables.py (vic-run codegen); do not edit. */",
             "#ifndef VIC_VARIABLES_H", "#define VIC_VARIABLES_H", "", "#include <stdbool.h>", "",
             f'#define VIC_TOKEN "{token()}"', ""]
    for v in VARIABLES:
        lines.append(f"#define {TYPE_ARRAY[v.type].upper()}_{_c_name(v.name)} {off[v.name]}"
                     f"  /* {v.name}[{v.count}] */" if v.count > 1 else
                     f"#define {TYPE_ARRAY[v.type].upper()}_{_c_name(v.name)} {off[v.name]}")
    lines += ["", f"#define N_REAL {sizes['Float64']}", f"#define N_INTEGER {sizes['Int32']}",
              f"#define N_BOOLEAN {sizes['Boolean']}", "",
              "typedef enum { T_FLOAT64, T_INT32, T_BOOLEAN, T_STRING } VarType;",
              "typedef enum { C_PARAMETER, C_INPUT, C_OUTPUT } Causality;",
              "typedef struct { unsigned vr3; VarType type; unsigned offset; unsigned count;",
              "                 Causality causality; const char *name; } VarInfo;", "",
              f"#define N_VARIABLES {len(VARIABLES)}",
              "static const VarInfo VARIABLES[N_VARIABLES] = {"]
    for k, v in enumerate(VARIABLES):
        lines.append(f"    {{{fmi3_value_reference(k)}, T_{v.type.upper()}, {off[v.name]}, "
                     f"{v.count}, C_{v.causality.upper()}, \"{v.name}\"}},")
    lines += ["};", ""]
    for kind, ctype in (("Float64", "double"), ("Int32", "int"), ("Boolean", "bool")):
        starts = []
        for v in VARIABLES:
            if v.type == kind:
                vals = v.starts() or [0] * v.count
                starts += [str(x).lower() if kind == "Boolean" else repr(float(x)) if
                           kind == "Float64" else str(int(x)) for x in vals]
        lines.append(f"static const {ctype} START_{TYPE_ARRAY[kind].upper()}[] = "
                     f"{{{', '.join(starts)}}};")
    law = ", ".join(f"R_{_c_name(name)}" for name in PARAMS)
    lines += ["", "/* Offsets of the torque law's parameter vector (vic/controller/law.py PARAMS). */",
              f"#define N_LAW_PARAMS {len(PARAMS)}",
              f"static const unsigned LAW_PARAMS[N_LAW_PARAMS] = {{{law}}};", "", "#endif", ""]
    return "\n".join(lines)
