"""One contract across the C/Python boundary (vic/controller/contract.py): the hand-written C
types none of its numbers, and a changed obstacle count goes through to a working FMU."""

import json
import re
import subprocess
import sys
from pathlib import Path

from vic.controller import contract

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ROOT / "fmu_src"
GEOMETRY = range(5)  # 0 .. 4: indices, 3-D vectors and quaternions, not contract numbers


def _code(text: str) -> str:
    """C text with comments, string and character literals blanked (lines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
        elif text.startswith("//", i):
            end = text.find("\n", i)
            i = n if end < 0 else end
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _defines(text: str) -> dict[str, str]:
    # (blanks, not \s: a guard's #define without a value must not take the next line's)
    return dict(re.findall(r"^[ \t]*#[ \t]*define[ \t]+(\w+)(?:[ \t]+(.*))?$", _code(text),
                           flags=re.M))


def _integers(line: str) -> list[int]:
    """The integer literals of a line of C (floats such as 1e-9 or 0.5 are not)."""
    numbers = re.finditer(r"(?<![\w.])(\d+\.?\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?)"
                          r"[uUlLfF]*(?![\w.])", line)
    return [int(m.group(1)) for m in numbers if m.group(1).isdigit()]


def _offences(text: str, contract_names: set[str]) -> list[str]:
    out = []
    for n, line in enumerate(_code(text).splitlines(), start=1):
        define = re.match(r"\s*#\s*define\s+(\w+)", line)
        if define and define.group(1) in contract_names:
            out.append(f"line {n}: #define {define.group(1)}, which contract.h defines")
        elif not define:
            big = [k for k in _integers(line) if k not in GEOMETRY]
            if big:
                out.append(f"line {n}: literal {big[0]}: name it (in the contract if the "
                           f"Python shares it): {line.strip()}")
    return out


def test_no_hand_written_c_types_a_shared_number():
    names = set(_defines((SOURCES / "generated" / "contract.h").read_text()))
    assert {"N_OBSTACLES", "OBSTACLE_ROW", "SCHEDULE_WIDTH", "LAW_ARGS", "LAW_RESULTS",
            "N_ONLINE", "N_JOINTS"} <= names
    offences = {}
    for path in sorted(SOURCES.glob("*.[ch]")):
        found = _offences(path.read_text(), names)
        if found:
            offences[path.name] = found
    assert offences == {}


def test_the_plants_hand_written_c_types_no_shared_number():
    plant = ROOT / "plant" / "fmu_src"
    names = set(_defines((plant / "generated" / "plant_contract.h").read_text()))
    assert {"PLANT_JOINTS", "PLANT_LOWER", "PLANT_EFFORT", "PLANT_W"} <= names
    offences = {path.name: found for path in sorted(plant.glob("*.[ch]"))
                if (found := _offences(path.read_text(), names))}
    assert offences == {}


def test_the_check_catches_a_typed_number():
    names = {"N_OBSTACLES"}
    assert _offences("double o[5 * 8];\n", names) == [
        "line 1: literal 5: name it (in the contract if the Python shares it): double o[5 * 8];"]
    assert _offences("#define N_OBSTACLES 8\n", names)[0].startswith("line 1: #define N_OBSTACLES")
    assert _offences("/* 104 numbers */ x = 1e-9 * y[3]; s = \"%104s\";\n", names) == []


def test_the_header_carries_the_contract():
    header = (SOURCES / "generated" / "contract.h").read_text()
    defines = _defines(header)
    assert defines["N_OBSTACLES"] == str(contract.N_OBSTACLES)
    assert defines["SCHEDULE_WIDTH"] == str(contract.SCHEDULE_WIDTH) == "122"
    assert defines["LAW_ARGS"] == str(len(contract.LAW_INPUTS))
    assert "typedef struct {\n    double lambda_pos_min;" in header


# Run in a fresh interpreter: contract.py is read from an edited copy, and everything after
# it (the laws, the variable table, the scenario checks, the runner) is built from that.
CHANGED_COUNT = r'''
import importlib.util, json, sys
from pathlib import Path
edited, src, out = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
spec = importlib.util.spec_from_file_location("vic.controller.contract", edited)
contract = importlib.util.module_from_spec(spec)
sys.modules[spec.name] = contract
spec.loader.exec_module(contract)
import vic.controller
vic.controller.contract = contract

from vic import resources
from vic.controller import codegen
codegen.write(src / "generated")
resources.fmu_sources = lambda: src  # the FMU is built from these sources

import dataclasses
from fmpy import read_model_description
from vic.scenario import ScenarioError, load
from vic.workflows.run import run
from vic.logs.reader import read

scenario = dataclasses.replace(load("one_obstacle").papers_law(), duration=3.0, output=out / "run.mcap")
summary = run(scenario)
log = read(scenario.output)
md = read_model_description(str(out / "run.fmi3.fmu"))
dims = {v.name: [d.start for d in v.dimensions] for v in md.modelVariables}
try:
    load_error = ""
    crowded = out / "crowded.toml"
    crowded.write_text(scenario.text + "".join(
        f"\n[[obstacles]]\nname = 'b{k}'\nradius = 0.01\nposition = [1, {k}, 1]\n"
        for k in range(3)))
    load(crowded)
except ScenarioError as exc:
    load_error = str(exc)
print(json.dumps({"dims": dims["obstacle.x"], "lambda": list(log.controller["lambda"].shape),
                  "lambda_max": float(log.controller["lambda"][:, 0].max()),
                  "clearance": summary.min_clearance["ball"], "stop": summary.stop_reason,
                  "load_error": load_error}))
'''


def test_a_changed_obstacle_count_regenerates_rebuilds_and_runs(tmp_path):
    source = (ROOT / "vic" / "controller" / "contract.py").read_text()
    assert "\nN_OBSTACLES = 8" in source
    edited = tmp_path / "contract.py"
    edited.write_text(source.replace("\nN_OBSTACLES = 8", "\nN_OBSTACLES = 3"))
    src = tmp_path / "fmu_src"
    src.mkdir()
    for path in SOURCES.glob("*.[ch]"):
        (src / path.name).write_text(path.read_text())
    result = subprocess.run([sys.executable, "-c", CHANGED_COUNT, str(edited), str(src),
                             str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    out = json.loads(result.stdout.splitlines()[-1])
    assert "#define N_OBSTACLES 3" in (src / "generated" / "contract.h").read_text()
    assert out["dims"] == [3]  # the model description: obstacle.x[3]
    assert out["lambda"] == [3000, 3]  # the log: three activations a step
    assert out["stop"] == "completed"
    assert out["lambda_max"] > 0.5 and out["clearance"] > 0  # the ball is avoided as before
    assert "4 obstacles, the FMU takes at most 3" in out["load_error"]
    assert "#define N_OBSTACLES 8" in (SOURCES / "generated" / "contract.h").read_text()
