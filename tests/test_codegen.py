"""The generated C, compiled here, against the CasADi functions it came from."""

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from vic.cli.main import main
from vic.controller import codegen
from vic.plant import codegen as plant_codegen

ROOT = Path(__file__).resolve().parents[1]

FUNCTIONS = ("tcp_pose", "jacobian", "gravity", "quat_rate")
# CasADi leaves the work-array parameters of small functions unused; everything else is an error.
CFLAGS = ["-O2", "-std=c99", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
          "-Wno-unused-parameter"]


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "a C compiler (cc) is needed to compile the generated model"
    out = tmp_path_factory.mktemp("gen")
    codegen.write(out)
    so = out / "libwam_model.so"
    subprocess.run([cc, *CFLAGS, str(out / "wam_model.c"), "-o", str(so), "-lm"], check=True)
    return ctypes.CDLL(str(so))


def _call(library, function, *inputs):
    """Evaluate a generated function through its C calling convention."""
    c_real_p = ctypes.POINTER(ctypes.c_double)
    name = function.name()
    sizes = [ctypes.c_longlong() for _ in range(4)]
    assert getattr(library, f"{name}_work")(*[ctypes.byref(s) for s in sizes]) == 0
    n_arg, n_res, n_iw, n_w = (s.value for s in sizes)
    args = [np.ascontiguousarray(x, dtype=float).ravel(order="F") for x in inputs]
    outs = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
    arg = (c_real_p * max(n_arg, 1))(*[a.ctypes.data_as(c_real_p) for a in args])
    res = (c_real_p * max(n_res, 1))(*[o.ctypes.data_as(c_real_p) for o in outs])
    iw = (ctypes.c_longlong * max(n_iw, 1))()
    w = (ctypes.c_double * max(n_w, 1))()
    assert getattr(library, name)(arg, res, iw, w, 0) == 0
    return [o.reshape(function.size_out(i), order="F") for i, o in enumerate(outs)]


def test_compiled_c_matches_casadi(library, model, random_configs):
    rng = np.random.default_rng(7)
    for q in random_configs:
        for attr in ("tcp_pose", "jacobian", "gravity"):
            f = getattr(model, attr)
            for c_out, ref in zip(_call(library, f, q), f.call([q])):
                assert np.allclose(c_out, np.array(ref), rtol=0, atol=1e-12), attr
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        (h,) = _call(library, model.quat_rate, quat)
        assert np.allclose(h, np.array(model.quat_rate(quat)), rtol=0, atol=1e-12)


def test_committed_generated_code_is_fresh():
    assert codegen.stale_files(ROOT / "fmu_src" / "generated") == [], \
        "run `vic-run codegen` and commit fmu_src/generated"
    assert plant_codegen.stale_files(ROOT / "plant" / "fmu_src" / "generated") == [], \
        "run `vic-run codegen` and commit plant/fmu_src/generated"


def test_codegen_command_writes_and_checks(tmp_path):
    runner = CliRunner()
    result = runner.invoke(main, ["codegen", "--check", "-o", str(tmp_path)])
    assert result.exit_code == 1 and "out of date" in result.output
    assert runner.invoke(main, ["codegen", "-o", str(tmp_path)]).exit_code == 0
    result = runner.invoke(main, ["codegen", "--check", "-o", str(tmp_path)])
    assert result.exit_code == 0 and "up to date" in result.output
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_file()) == sorted(codegen.GENERATED)
    assert sorted(p.name for p in (tmp_path / "plant").iterdir()) == \
        sorted(plant_codegen.GENERATED)


def test_the_inline_min_and_max_give_the_c_librarys_bits(tmp_path):
    """codegen.INLINE_MINMAX and controller.c's clamp against fmax and fmin, bit for bit, on
    signed zeros, NaNs, infinities and ordinary numbers (every ordered pair)."""
    inline_max, inline_min = (line.strip()[len("return "):-1]
                              for line in codegen.INLINE_MINMAX.values())
    controller = (ROOT / "fmu_src" / "controller.c").read_text()
    clamp = controller[controller.index("static double clamp("):]
    clamp = clamp[:clamp.index("\n}\n") + 3]
    source = tmp_path / "minmax.c"
    source.write_text(f"""#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
static double max_of(double x, double y) {{ return {inline_max}; }}
static double min_of(double x, double y) {{ return {inline_min}; }}
{clamp}
static uint64_t bits(double x) {{ uint64_t u; memcpy(&u, &x, 8); return u; }}
int main(void) {{
    volatile double v[] = {{0.0, -0.0, 1.0, -1.0, NAN, -NAN, INFINITY, -INFINITY, 1e-300, 2.5}};
    int n = sizeof v / sizeof v[0], bad = 0, checked = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) {{
            double a = v[i], b = v[j];
            bad += bits(fmax(a, b)) != bits(max_of(a, b));
            bad += bits(fmin(a, b)) != bits(min_of(a, b));
            for (int k = 0; k < n; k++, checked++)
                bad += bits(fmin(fmax(a, b), v[k])) != bits(clamp(a, b, v[k]));
        }}
    printf("%d %d\\n", bad, checked);
    return 0;
}}
""")
    exe = tmp_path / "minmax"
    subprocess.run(["cc", "-O2", "-std=c99", str(source), "-o", str(exe), "-lm"], check=True)
    bad, checked = map(int, subprocess.run([str(exe)], capture_output=True, text=True,
                                           check=True).stdout.split())
    assert checked == 1000 and bad == 0


def test_the_generated_min_and_max_are_inline():
    text = (ROOT / "fmu_src" / "generated" / "vic_law.c").read_text()
    assert "casadi_real casadi_fmax(" in text and "fmax(x, y)" not in text
    assert "fmin(x, y)" not in text
