"""Build the controller FMU (FMI 3.0 or 2.0) from its C sources and pack it with a schedule.

The binary depends only on the C sources, never on the scenario: it is compiled once per
FMI version and cached (by a hash of sources and flags); the schedule goes into resources/.
Each object file is cached too (by its source, the headers and the flags), so the large
generated laws compile once for both FMI versions, and the objects compile in parallel.
The C sources travel in sources/ so that `fmpy compile` can rebuild the binary. The sources
are vic's own (vic.fmu_src, fmu_src/ of the checkout) unless a folder is given.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

import fmpy

import vic
from vic import cache, outputs, resources
from vic.controller import contract as V
from vic.errors import RunError

MODEL_IDENTIFIER = "vic_controller"
# the FMI wrappers and what else both FMUs share (fmu_src/; the plant's FMU carries copies):
# each model implements model.h, which the wrappers call
SHARED = ("fmi3.c", "fmi2.c", "fmu_common.c", "fmu_common.h", "fmi3_unsupported.c",
          "fmi3_unsupported.h", "model.h")
WRAPPERS = {3: ("fmi3.c", "fmi3_unsupported.c"), 2: ("fmi2.c",)}
# -fno-semantic-interposition: CasADi's helpers (casadi_sq, casadi_fmax) are global functions, which
# -fPIC would otherwise call through the PLT, spilling registers at each of 90 calls a step;
# -fno-math-errno: sqrt as one instruction (nothing reads errno). The same numbers either way.
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-fno-semantic-interposition", "-fno-math-errno", "-Wall",
          "-Wextra", "-Werror", "-pedantic"]
# CasADi's generated C leaves work-array parameters unused; everything else stays an error.
GENERATED_CFLAGS = CFLAGS + ["-Wno-unused-parameter"]


@dataclass(frozen=True)
class CSources:
    """The C files of an FMU, relative to its source folder."""

    identifier: str  # the model identifier: the binary's name
    model: tuple[str, ...]  # hand-written C of the model (not the FMI wrappers)
    generated: tuple[str, ...]  # generated C (compiled with GENERATED_CFLAGS)
    headers: tuple[str, ...]
    wrapped: bool = True  # False: not an FMU (vic.cosim.loop's helper), no FMI wrappers
    python: bool = False  # True: it calls Python's C API (loaded by ctypes.PyDLL, this Python)

    def sources(self, fmi: int) -> list[str]:
        """The C files of the FMU for FMI version `fmi` (3 or 2)."""
        return [*self.model, *(WRAPPERS[fmi] if self.wrapped else ()), *self.generated]


CONTROLLER = CSources(
    MODEL_IDENTIFIER, ("controller.c", "controller_model.c", "schedule.c", "fmu_common.c"),
    ("generated/vic_law.c", "generated/vic_law_dynamic.c"),
    ("controller.h", "schedule.h", "fmu_common.h", "fmi3_unsupported.h", "model.h",
     "generated/contract.h", "generated/vic_law.h", "generated/vic_law_dynamic.h"))
HAND_WRITTEN, GENERATED, HEADERS = CONTROLLER.model, CONTROLLER.generated, CONTROLLER.headers
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"


class ExportError(RunError):
    """The FMU could not be built; the message says why."""


def sources(fmi: int) -> list[str]:
    """The C files of the controller FMU for FMI version `fmi` (3 or 2), relative to fmu_src/."""
    return CONTROLLER.sources(fmi)


def binary_path(fmi: int, identifier: str = MODEL_IDENTIFIER) -> str:
    """Where the binary sits in the FMU: the platform folder and suffix FMPy knows for
    this machine (FMI 3: x86_64-linux, FMI 2: linux64)."""
    folder = fmpy.platform_tuple if fmi == 3 else fmpy.platform
    return f"binaries/{folder}/{identifier}{fmpy.sharedLibraryExtension}"


def _digest(src: Path, names, prefix: str = "") -> str:
    """sha256 of `prefix` and of each file's name and bytes, in the order given."""
    digest = hashlib.sha256(prefix.encode())
    for name in names:
        digest.update(name.encode() + (src / name).read_bytes())
    return digest.hexdigest()


def sources_digest() -> str:
    """sha256 of vic's own C sources and headers (both FMI versions): what the controller
    computes, whatever the scenario."""
    return _digest(resources.fmu_sources(), sorted({*sources(3), *sources(2), *HEADERS}))


def build_binary(fmi: int, src: Path | None = None, spec: CSources = CONTROLLER) -> Path:
    """Compile (or reuse) the shared library of the FMU `spec` (default the controller's) for
    FMI version `fmi` from the C sources in `src` (default: vic's own); return its path."""
    if fmi not in (2, 3):
        raise ExportError(f"FMI version {fmi}: expected 3 or 2")
    src = resources.fmu_sources() if src is None else Path(src)
    missing = [name for name in (*spec.sources(fmi), *spec.headers) if not (src / name).is_file()]
    if missing:
        raise ExportError(f"{src}: C sources missing: {', '.join(missing)}")
    given = os.environ.get("CC")
    cc = shutil.which(given) if given else shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise ExportError(f"no C compiler found ({f'CC={given}' if given else 'cc or gcc'}; "
                          "install one or set CC)")
    python = _python_flags() if spec.python else ([], [])
    tag = [sys.implementation.cache_tag, *python[0]] if spec.python else []
    headers = _digest(src, spec.headers, " ".join([cc, *CFLAGS, *GENERATED_CFLAGS, *tag]))
    digest = _digest(src, spec.sources(fmi), f"{fmi} {headers}")
    suffix = fmpy.sharedLibraryExtension
    out = cache.folder("fmu") / f"{spec.identifier}-fmi{fmi}-{digest[:16]}{suffix}"
    if out.exists():
        return out
    with concurrent.futures.ThreadPoolExecutor(os.cpu_count() or 1) as pool:
        objects = list(pool.map(lambda name: _compile(cc, src, name, headers,
                                                      name in spec.generated, python[0]),
                                spec.sources(fmi)))
    with _partial(out) as partial:
        _run([cc, "-shared", "-o", str(partial), *map(str, objects), "-lm", *python[1]])
    return out


def _python_flags() -> tuple[list[str], list[str]]:
    """The compiler's and the linker's flags of a library that calls this Python's C API:
    its headers, its symbols found when it is loaded."""
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        raise ExportError(f"Python's C headers are not in {include} (vic's PyBullet loop is "
                          f"compiled against them): install them (Debian, Ubuntu: python3-dev)")
    return ([f"-I{include}"],
            ["-undefined", "dynamic_lookup"] if sys.platform == "darwin" else [])


@contextlib.contextmanager
def _partial(out: Path):
    """A file name beside `out` to write to; renamed to `out` if all went well (atomic, so
    other processes sharing the cache see the whole file or none)."""
    handle, name = tempfile.mkstemp(dir=out.parent, prefix=out.name, suffix=".part")
    os.close(handle)
    try:
        yield Path(name)
        os.replace(name, out)
    finally:
        Path(name).unlink(missing_ok=True)


def _compile(cc: str, src: Path, name: str, headers: str, generated: bool,
             extra: list[str]) -> Path:
    """The object file of source `name`, compiled or from the cache."""
    out = cache.folder("fmu") / f"{Path(name).stem}-{_digest(src, [name], headers)[:16]}.o"
    if out.exists():
        return out
    flags = GENERATED_CFLAGS if generated else CFLAGS
    with _partial(out) as partial:
        _run([cc, *flags, f"-I{src}", f"-I{FMI_HEADERS}", *extra, "-c", str(src / name), "-o",
              str(partial)])
    return out


def _run(command: list[str]) -> None:
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise ExportError(f"compiling the FMU failed:\n$ {' '.join(command)}\n{result.stderr}")


# -- model descriptions --------------------------------------------------------------
def _units(variables) -> list[str]:
    return sorted({v.unit for v in variables if v.unit})


def start_text(v: V.Var, value) -> str:
    if v.type == "Boolean":
        return "true" if value else "false"
    return repr(float(value)) if v.type == "Float64" else str(value)


def range_attributes(v: V.Var) -> dict:
    return {key: str(value) for key, value in (("min", v.min), ("max", v.max))
            if value is not None}


# SI base units of every unit the variables use (exponents, as FMI's BaseUnit).
BASE_UNITS = {
    "m": {"m": 1}, "s": {"s": 1}, "1/s": {"s": -1}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2}, "N.s/m": {"kg": 1, "s": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/s": {"kg": 1, "m": 2, "s": -3}, "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3}, "m/s2": {"m": 1, "s": -2},
}


def common_elements(root: ET.Element, stop_time: float, variables,
                    events: str = "schedule loading, torque limits", step: float = 0.001) -> None:
    """The unit definitions of `variables`' units, the log categories and the default
    experiment of a model description."""
    units = ET.SubElement(root, "UnitDefinitions")
    for unit in _units(variables):
        element = ET.SubElement(units, "Unit", name=unit)
        ET.SubElement(element, "BaseUnit", {k: str(v) for k, v in BASE_UNITS[unit].items()})
    categories = ET.SubElement(root, "LogCategories")
    for name, text in (("logEvents", events),
                       ("logStatusWarning", "warnings"), ("logStatusError", "errors")):
        ET.SubElement(categories, "Category", name=name, description=text)
    ET.SubElement(root, "DefaultExperiment", startTime="0", stopTime=repr(stop_time),
                  stepSize=repr(step))


def _robot(robot):
    from vic.model.robots import WAM

    return WAM if robot is None else robot


def _describe(robot) -> str:
    return (f"Variable impedance control of the {robot.title}; joints "
            f"{', '.join(robot.joint_names)}")


def model_description_fmi3(stop_time: float, robot=None, scalar: bool = False) -> str:
    """modelDescription.xml of FMI 3.0 for `robot` (default the WAM); `stop_time` (s) is the
    schedule's end. `scalar`: one variable per element, named as FMI 2 names them (value
    references contract.SCALAR_BASE[type] + offset), which SSP 1.0 can connect."""
    robot = _robot(robot)
    n = len(robot.joint_names)
    root = ET.Element("fmiModelDescription", fmiVersion="3.0", modelName=MODEL_IDENTIFIER,
                      instantiationToken=V.token(robot),
                      generationTool=f"vic {vic.__version__}",
                      variableNamingConvention="structured", description=_describe(robot))
    ET.SubElement(root, "CoSimulation", modelIdentifier=MODEL_IDENTIFIER,
                  canHandleVariableCommunicationStepSize="true", canGetAndSetFMUState="true",
                  canSerializeFMUState="true", providesDirectionalDerivatives="true",
                  hasEventMode="false")
    common_elements(root, stop_time, V.variables(robot))
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", name="time", valueReference="0",
                  causality="independent", variability="continuous")
    outputs = []
    for k, v in enumerate(V.variables(robot)):
        attrs = {"causality": v.causality, "variability": v.variability,
                 "description": v.description}
        if v.unit and v.type == "Float64":
            attrs["unit"] = v.unit
        attrs.update(range_attributes(v))
        if scalar:
            elements = [(name, str(V.fmi3_scalar_value_reference(v, e, n)),
                         v.starts()[e] if v.starts() else None)
                        for e, name in enumerate(v.fmi2_names())]
        else:
            starts = " ".join(start_text(v, x) for x in v.starts()) if v.starts() else None
            elements = [(v.name, str(V.fmi3_value_reference(k)), starts)]
        for name, vr, start in elements:
            element_attrs = {"name": name, "valueReference": vr, **attrs}
            if start is not None and v.type != "String":
                element_attrs["start"] = start if not scalar else start_text(v, start)
            elem = ET.SubElement(variables, v.type, element_attrs)
            if v.type == "String":
                ET.SubElement(elem, "Start", value=str(v.start))
            if v.count > 1 and not scalar:
                ET.SubElement(elem, "Dimension", start=str(v.count))
            if v.causality == "output":
                outputs.append(vr)
    model_structure(root, outputs, 3)
    return xml_text(root)


def model_description_fmi2(stop_time: float, robot=None) -> str:
    """modelDescription.xml of FMI 2.0 for `robot` (default the WAM); `stop_time` (s) is the
    schedule's end."""
    robot = _robot(robot)
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName=MODEL_IDENTIFIER,
                      guid=V.token(robot), generationTool=f"vic {vic.__version__}",
                      variableNamingConvention="structured", numberOfEventIndicators="0",
                      description=_describe(robot))
    cs = ET.SubElement(root, "CoSimulation", modelIdentifier=MODEL_IDENTIFIER,
                       canHandleVariableCommunicationStepSize="true",
                       canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                       providesDirectionalDerivative="true")
    files = ET.SubElement(cs, "SourceFiles")
    for name in sources(2):
        ET.SubElement(files, "File", name=name)
    common_elements(root, stop_time, V.variables(robot))
    variables = ET.SubElement(root, "ModelVariables")
    off, outputs, index = V.offsets(), [], 0
    for v in V.variables(robot):
        for e, name in enumerate(v.fmi2_names()):
            index += 1
            elem = ET.SubElement(variables, "ScalarVariable", name=name,
                                 valueReference=str(off[v.name] + e), causality=v.causality,
                                 variability=v.variability, description=v.description)
            attrs = {}
            if v.starts():
                attrs["start"] = str(v.start) if v.type == "String" else start_text(v, v.starts()[e])
            if v.unit and v.type == "Float64":
                attrs["unit"] = v.unit
            attrs.update(range_attributes(v))
            ET.SubElement(elem, {"Float64": "Real", "Int32": "Integer"}.get(v.type, v.type),
                          attrs)
            if v.causality == "output":
                outputs.append(index)
    model_structure(root, outputs, 2)
    return xml_text(root)


def model_structure(root: ET.Element, outputs: list[str], fmi: int) -> None:
    """The ModelStructure of a model description: the outputs, also the initial unknowns
    (FMI 3: by value reference; FMI 2: by index in ModelVariables)."""
    structure = ET.SubElement(root, "ModelStructure")
    if fmi == 3:
        for tag in ("Output", "InitialUnknown"):
            for vr in outputs:
                ET.SubElement(structure, tag, valueReference=vr)
        return
    for tag in ("Outputs", "InitialUnknowns"):
        group = ET.SubElement(structure, tag)
        for i in outputs:
            ET.SubElement(group, "Unknown", index=str(i))


def build_description(spec: CSources = CONTROLLER) -> str:
    """sources/buildDescription.xml (FMI 3) of the FMU `spec`."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=spec.identifier)
    files = ET.SubElement(config, "SourceFileSet", language="C99")
    for name in spec.sources(3):
        ET.SubElement(files, "SourceFile", name=name)
    return xml_text(root)


def fmu_files(spec: CSources, fmi: int, src: Path, description: str, binary: Path) -> dict:
    """An FMU's files but its resources: the model description, the binary, the C sources."""
    files = {"modelDescription.xml": description.encode(),
             binary_path(fmi, spec.identifier): binary.read_bytes()}
    files.update({f"sources/{name}": (src / name).read_bytes()
                  for name in (*spec.sources(fmi), *spec.headers)})
    if fmi == 3:
        files["sources/buildDescription.xml"] = build_description(spec).encode()
    return files


def xml_text(root: ET.Element) -> str:
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _schedule_end(schedule: Path) -> float:
    """The last sample time of a schedule file (its last line's first number), s."""
    last = schedule.read_text().rstrip("\n").rsplit("\n", 1)[-1]
    try:
        return float(last.split()[0])
    except (IndexError, ValueError):
        raise ExportError(f"{schedule}: its last line holds no sample time") from None


def _generated_headers() -> set[str]:
    return {name for name in HEADERS if name.startswith("generated/")}


def robot_sources(robot=None) -> Path:
    """The C sources of the controller of `robot`: vic's own for the WAM (fmu_src/), else
    vic's hand-written C with the robot's generated C (vic.controller.codegen), written once
    into vic's cache, keyed by the robot's model (vic.model.cached.model_key: its URDF and
    links, the model's code, CasADi's version), the C sources and the law's code."""
    from vic.model.robots import WAM

    shipped = resources.fmu_sources()
    if robot is None or robot == WAM:
        return shipped
    from vic.controller import codegen
    from vic.model.cached import model_key

    digest = hashlib.sha256(f"{model_key(robot)} {sources_digest()}".encode())
    for module in sorted(Path(__file__).parent.glob("*.py")):  # the laws and the contract
        digest.update(module.read_bytes())
    folder = cache.folder("robots") / f"{robot.name}-{digest.hexdigest()[:16]}"
    if not (folder / "generated" / "contract.h").is_file():
        partial = Path(tempfile.mkdtemp(prefix=f"{folder.name}.", dir=folder.parent))
        try:
            for name in {*sources(3), *sources(2), *HEADERS} - {*GENERATED, *_generated_headers()}:
                shutil.copyfile(shipped / name, partial / name)
            codegen.write(partial / "generated", robot)
            with contextlib.suppress(OSError):  # another process made it first: use that
                partial.rename(folder)
        finally:
            shutil.rmtree(partial, ignore_errors=True)
    return folder


def export(schedule: str | Path, out: str | Path, fmi: int = 3, src: Path | None = None,
           robot=None, scalar: bool = False) -> Path:
    """Write the controller FMU of `robot` (default the WAM) with `schedule` as its resource,
    built from the C sources in `src` (default: the robot's, robot_sources); return its
    path. `scalar`: an FMI 3 model description with one variable per element (for SSP)."""
    src = robot_sources(robot) if src is None else Path(src)
    binary = build_binary(fmi, src)
    stop_time = _schedule_end(Path(schedule))
    description = (model_description_fmi3(stop_time, robot, scalar) if fmi == 3
                   else model_description_fmi2(stop_time, robot))
    files = fmu_files(CONTROLLER, fmi, src, description, binary)
    files["resources/schedule.vics"] = Path(schedule).read_bytes()
    return pack(out, files, [schedule], "FMU")


def pack(out: str | Path, files: dict[str, bytes], inputs, what: str) -> Path:
    """Write the zip archive `out` (an FMU, an SSP) of `files` (name: bytes) all at once
    (vic.outputs.writing: never over one of `inputs`); the same files give the same bytes."""
    # level 1: the generated C deflates four times faster, to a file a quarter larger
    with outputs.writing(out, inputs, what=what) as partial, \
            zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in files.items():  # fixed dates: the same inputs give the same bytes
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, data, compresslevel=1)
    return Path(out)
