"""Generate C for the symbolic WAM and the controller's torque laws with casadi.CodeGenerator.

One command regenerates fmu_src/generated/ (nobody edits it by hand):

    python -m vic.model.codegen          (or: vic-run codegen)

vic_law.{c,h} hold the torque laws vic_law0..2 and their Jacobians vic_law0..2_jac
(vic/controller/law.py), and variables.h the FMU's variable table (vic/controller/variables.py);
the FMU compiles these. wam_model.{c,h} hold the model alone, with
four CasADi functions, each called as
`int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem)`
with work sizes from `f_work`; matrices are column-major:
    wam_tcp_pose(q[7]) -> pos[3], quat[4] (w, x, y, z)
    wam_jacobian(q[7]) -> J[6x7] (linear rows over angular rows, base frame)
    wam_gravity(q[7])  -> g[7]
    wam_quat_rate(Q[4]) -> H[3x4] (paper Eq. 30)
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import casadi as ca

from vic.controller import variables
from vic.controller.law import laws, torque_jacobians
from vic.model.wam import build_model

DEFAULT_OUT = Path(__file__).resolve().parents[2] / "fmu_src" / "generated"
GENERATED = ("wam_model.c", "wam_model.h", "vic_law.c", "vic_law.h", "variables.h")


def _generate(basename: str, functions) -> dict[str, str]:
    gen = ca.CodeGenerator(f"{basename}.c", {"with_header": True})
    for f in functions:
        gen.add(f)
    with tempfile.TemporaryDirectory() as tmp:
        gen.generate(tmp + "/")
        return {name: (Path(tmp) / name).read_text() for name in (f"{basename}.c", f"{basename}.h")}


def generate() -> dict[str, str]:
    """The generated files' names and texts."""
    model = build_model()
    law = laws(model)
    files = _generate("wam_model", (model.tcp_pose, model.jacobian, model.gravity, model.quat_rate))
    files.update(_generate("vic_law", (*law.values(), *torque_jacobians(law).values())))
    files["variables.h"] = variables.c_header()
    return files


def write(folder: str | Path = DEFAULT_OUT) -> list[Path]:
    """Write the generated files into `folder` (created if missing); return their paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in generate().items():
        (folder / name).write_text(text)
        paths.append(folder / name)
    return paths


def stale_files(folder: str | Path = DEFAULT_OUT) -> list[str]:
    """Names of the generated files in `folder` that are missing or differ from a fresh run."""
    folder = Path(folder)
    return [name for name, text in generate().items()
            if not (folder / name).is_file() or (folder / name).read_text() != text]


if __name__ == "__main__":
    for path in write(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT):
        print(f"wrote {path}")
