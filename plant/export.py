"""Build the plant FMU (FMI 3.0 or 2.0): the arm of a robot as a co-simulation FMU
(docs/plant-fmu.md), from plant/fmu_src/ with the FMI wrappers' shared files of fmu_src/.

Its C sources are put together once per robot in vic's cache (the WAM's generated dynamics are
the shipped ones, another robot's are generated), and compiled as the controller's are
(vic.controller.export.build_binary: cached by the sources' hash). FMI 3 FMUs have array
variables (`q` with N elements) unless `scalar`: then each element is a variable of its own
(`q[1]`..`q[N]`, as in FMI 2), which SSP 1.0 can connect.
"""

from __future__ import annotations

import contextlib
import hashlib
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import vic
from vic import cache, resources
from vic.controller import export as controller_export
from vic.controller.export import (CSources, build_binary, common_elements, fmu_files,
                                   model_structure, pack, range_attributes, start_text,
                                   xml_text)
from vic.plant import codegen, contract

MODEL_IDENTIFIER = "vic_plant"
PLANT = CSources(
    MODEL_IDENTIFIER, ("plant.c", "plant_fmu.c", "fmu_common.c"),
    ("generated/plant_dynamics.c",),
    ("plant.h", "plant_fmu.h", "fmu_common.h", "fmi3_unsupported.h", "model.h",
     "generated/plant_contract.h", "generated/plant_dynamics.h"))
OWN = ("plant.c", "plant.h", "plant_fmu.c", "plant_fmu.h")
STOP_TIME = 10.0  # s, the default experiment's (a scenario's SSP gives its own)


def _robot(robot):
    from vic.model.robots import WAM

    return WAM if robot is None else robot


def plant_sources(robot=None) -> Path:
    """The plant FMU's C sources for `robot` (default the WAM), put together in vic's cache
    (keyed by the sources and, for a robot other than the WAM, its model)."""
    from vic.model.robots import WAM

    robot = _robot(robot)
    own = Path(resources.path("vic.plant", "fmu_src"))
    shared = resources.fmu_sources()
    texts = {name: (own / name).read_bytes() for name in OWN}
    texts |= {name: (shared / name).read_bytes() for name in controller_export.SHARED}
    if robot == WAM:
        texts |= {f"generated/{name}": (own / "generated" / name).read_bytes()
                  for name in codegen.GENERATED}
        key = ""
    else:
        from vic.model.cached import model_key

        key = model_key(robot) + "".join(
            Path(m.__file__).read_text() for m in (codegen, contract))
    digest = hashlib.sha256(key.encode())
    for name in sorted(texts):
        digest.update(name.encode() + texts[name])
    folder = cache.folder("plants") / f"{robot.name}-{digest.hexdigest()[:16]}"
    if not (folder / "generated" / "plant_contract.h").is_file():
        partial = Path(tempfile.mkdtemp(prefix=f"{folder.name}.", dir=folder.parent))
        try:
            for name, data in texts.items():
                (partial / name).parent.mkdir(parents=True, exist_ok=True)
                (partial / name).write_bytes(data)
            if robot != WAM:
                codegen.write(partial / "generated", robot)
            with contextlib.suppress(OSError):  # another process made it first: use that
                partial.rename(folder)
        finally:
            shutil.rmtree(partial, ignore_errors=True)
    return folder


def _describe(robot) -> str:
    return (f"The {robot.title} under joint torques and a wrench at its TCP; joints "
            f"{', '.join(robot.joint_names)}")


def _scalar_variables(robot):
    """(name, Var, element, offset) of every element, FMI 2's way of naming them."""
    off = contract.offsets(len(robot.ready))
    for v in contract.variables(robot):
        for e, name in enumerate(v.fmi2_names()):
            yield name, v, e, off[v.name] + e


def _attributes(v, value=None) -> dict:
    attrs = {}
    if v.unit:
        attrs["unit"] = v.unit
    if value is not None:
        attrs["start"] = value
    attrs.update(range_attributes(v))
    return attrs


def model_description_fmi3(robot=None, scalar: bool = False, stop_time: float = STOP_TIME) -> str:
    """modelDescription.xml of FMI 3.0 for `robot` (default the WAM); `scalar`: one variable
    per element (value references contract.SCALAR_BASE + offset)."""
    robot = _robot(robot)
    root = ET.Element("fmiModelDescription", fmiVersion="3.0", modelName=MODEL_IDENTIFIER,
                      instantiationToken=contract.token(robot),
                      generationTool=f"vic {vic.__version__}",
                      variableNamingConvention="structured", description=_describe(robot))
    ET.SubElement(root, "CoSimulation", modelIdentifier=MODEL_IDENTIFIER,
                  canHandleVariableCommunicationStepSize="true", canGetAndSetFMUState="true",
                  canSerializeFMUState="true", hasEventMode="false")
    common_elements(root, stop_time, contract.variables(robot), events="none", step=0.001)
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", name="time", valueReference="0",
                  causality="independent", variability="continuous")
    outputs = []
    if scalar:
        for name, v, e, offset in _scalar_variables(robot):
            vr = str(contract.SCALAR_BASE + offset)
            start = start_text(v, v.starts()[e]) if v.starts() else None
            ET.SubElement(variables, "Float64", name=name, valueReference=vr,
                          causality=v.causality, variability=v.variability,
                          description=v.description, **_attributes(v, start))
            if v.causality == "output":
                outputs.append(vr)
    else:
        for k, v in enumerate(contract.variables(robot)):
            vr = str(contract.fmi3_value_reference(k))
            start = " ".join(start_text(v, x) for x in v.starts()) if v.starts() else None
            element = ET.SubElement(variables, "Float64", name=v.name, valueReference=vr,
                                    causality=v.causality, variability=v.variability,
                                    description=v.description, **_attributes(v, start))
            if v.count > 1:
                ET.SubElement(element, "Dimension", start=str(v.count))
            if v.causality == "output":
                outputs.append(vr)
    model_structure(root, outputs, 3)
    return xml_text(root)


def model_description_fmi2(robot=None, stop_time: float = STOP_TIME) -> str:
    """modelDescription.xml of FMI 2.0 for `robot` (default the WAM)."""
    robot = _robot(robot)
    root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName=MODEL_IDENTIFIER,
                      guid=contract.token(robot), generationTool=f"vic {vic.__version__}",
                      variableNamingConvention="structured", numberOfEventIndicators="0",
                      description=_describe(robot))
    cs = ET.SubElement(root, "CoSimulation", modelIdentifier=MODEL_IDENTIFIER,
                       canHandleVariableCommunicationStepSize="true",
                       canGetAndSetFMUstate="true", canSerializeFMUstate="true")
    files = ET.SubElement(cs, "SourceFiles")
    for name in PLANT.sources(2):
        ET.SubElement(files, "File", name=name)
    common_elements(root, stop_time, contract.variables(robot), events="none", step=0.001)
    variables = ET.SubElement(root, "ModelVariables")
    outputs = []
    for index, (name, v, e, offset) in enumerate(_scalar_variables(robot), start=1):
        element = ET.SubElement(variables, "ScalarVariable", name=name,
                                valueReference=str(offset), causality=v.causality,
                                variability=v.variability, description=v.description)
        start = start_text(v, v.starts()[e]) if v.starts() else None
        ET.SubElement(element, "Real", _attributes(v, start))
        if v.causality == "output":
            outputs.append(index)
    model_structure(root, outputs, 2)
    return xml_text(root)


def export_plant(out: str | Path, fmi: int = 3, robot=None, *, scalar: bool = False,
                 stop_time: float = STOP_TIME) -> Path:
    """Write the plant FMU of `robot` (default the WAM) to `out`; return its path."""
    robot = _robot(robot)
    src = plant_sources(robot)
    binary = build_binary(fmi, src, PLANT)
    description = (model_description_fmi3(robot, scalar, stop_time) if fmi == 3
                   else model_description_fmi2(robot, stop_time))
    return pack(out, fmu_files(PLANT, fmi, src, description, binary), [], "FMU")
