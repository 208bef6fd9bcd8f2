"""Generate the C that the FMU compiles: fmu_src/generated/ (nobody edits it by hand).

    vic-run codegen              writes it into the checkout; --check only compares

- wam_model.{c,h}: the symbolic WAM alone (vic/model/arm.py), four CasADi functions, each
  called as `int f(const casadi_real** arg, casadi_real** res, casadi_int* iw,
  casadi_real* w, int mem)` with work sizes from `f_work`; matrices are column-major:
      wam_tcp_pose(q[7]) -> pos[3], quat[4] (w, x, y, z)
      wam_jacobian(q[7]) -> J[6x7] (linear rows over angular rows, base frame)
      wam_gravity(q[7])  -> g[7]
      wam_mass_matrix(q[7]) -> M[7x7]
      wam_quat_rate(Q[4]) -> H[3x4] (paper Eq. 30)
- vic_law.{c,h}: the torque laws vic_law0..2, vic_law2_few (mode 2 with the first
  contract.FEW_OBSTACLES obstacle slots only) and their directional derivatives
  vic_law0..2_fwd (vic/controller/law.py), with the kinematic null-space projector;
- vic_law_dynamic.{c,h}: vic_law1_dynamic, vic_law2_dynamic, vic_law2_dynamic_few and their
  derivatives, with the dynamically consistent one (its own file: it is large, and compiles
  beside the other);
- contract.h: the variable table and every number the C shares with the Python
  (vic/controller/contract.py).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import casadi as ca

from vic.controller import contract
from vic.controller.law import (arm_direction, arm_keep, arm_push, keep_directions, laws,
                                torque_directions)
from vic.model import geometry
from vic.model.arm import model_of

GENERATED = ("wam_model.c", "wam_model.h", "vic_law.c", "vic_law.h", "vic_law_dynamic.c",
             "vic_law_dynamic.h", "contract.h")


# CasADi's casadi_fmax and casadi_fmin call C's fmax and fmin, library calls that compilers
# inline only under -ffinite-math-only. These comparisons give the same bits (a NaN argument
# gives the other; tests/test_codegen.py checks them against the C library), inline.
INLINE_MINMAX = {"  return fmax(x, y);\n": "  return x > y || y != y ? x : y;\n",
                 "  return fmin(x, y);\n": "  return x < y || y != y ? x : y;\n"}


def c_files(basename: str, functions) -> dict[str, str]:
    """BASENAME.c and BASENAME.h of the CasADi `functions` (names -> texts)."""
    gen = ca.CodeGenerator(f"{basename}.c", {"with_header": True})
    for f in functions:
        gen.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        gen.generate(tmp + "/")
        texts = {name: (Path(tmp) / name).read_text() for name in (f"{basename}.c", f"{basename}.h")}
    return {name: _inline_minmax(text) for name, text in texts.items()}


def _inline_minmax(text: str) -> str:
    for helper, (call, inline) in zip(("casadi_fmax", "casadi_fmin"), INLINE_MINMAX.items()):
        if f"casadi_real {helper}(" in text:
            if call not in text:
                raise RuntimeError(f"CasADi's {helper} changed: update codegen.INLINE_MINMAX")
            text = text.replace(call, inline)
    return text


def generate(robot=None) -> dict[str, str]:
    """The generated files' names and texts, for `robot` (a vic.model.robots.Robot; default
    the WAM, whose files are fmu_src/generated/)."""
    if robot is None:
        from vic.model.robots import WAM as robot
    model = model_of(robot)
    files = c_files("wam_model", (model.tcp_pose, model.jacobian, model.gravity,
                                    model.mass_matrix, model.quat_rate))
    links = geometry.tree(robot.description, robot.chain)
    capsules = geometry.capsules(geometry.collision_shapes(robot.description, links), links)
    push, keep = arm_push(model, capsules), arm_keep(model)
    arm = (push, arm_push(model, capsules, steered=False), arm_direction(push), *keep.values(),
           *keep_directions(model).values())
    for name, null_space in (("vic_law", 0), ("vic_law_dynamic", 1)):
        law = laws(model, null_space, robot.wrist, robot.ready)
        few = laws(model, null_space, robot.wrist, robot.ready, few=True)[2]
        extra = arm if null_space == 0 else ()
        files.update(c_files(name, (*law.values(), few, *torque_directions(law).values(),
                                    *extra)))
    files["contract.h"] = contract.c_header(robot)
    return files


def write(folder: str | Path, robot=None) -> list[Path]:
    """Write the generated files into `folder` (created if missing); return their paths."""
    return write_texts(folder, generate(robot))


def stale_files(folder: str | Path) -> list[str]:
    """Names of the generated files in `folder` that are missing or differ from a fresh run."""
    return stale_texts(folder, generate())


def write_texts(folder: str | Path, texts: dict[str, str]) -> list[Path]:
    """Write file name -> text into `folder` (created if missing); return the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in texts.items():
        (folder / name).write_text(text)
    return [folder / name for name in texts]


def stale_texts(folder: str | Path, texts: dict[str, str]) -> list[str]:
    """The names of `texts` whose file in `folder` is missing or holds another text."""
    folder = Path(folder)
    return [name for name, text in texts.items()
            if not (folder / name).is_file() or (folder / name).read_text() != text]
