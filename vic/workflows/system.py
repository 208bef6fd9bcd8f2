"""The whole loop of a scenario as an SSP 1.0 archive (`vic-run export-system`): the controller
FMU and the plant FMU under resources/, SystemStructure.ssd at the root wiring them with scalar
connections (plant q, dq -> controller; controller tau -> plant), the scenario's values as
parameter bindings and its time as the default experiment (docs/ssp.md).

SSP 1.0 connects scalars only, so FMI 3 FMUs inside it have one variable per element
(`q[1]`..`q[N]`, as FMI 2 names them: the export's scalar interface). What a static system
cannot carry is refused, naming the key: a moving obstacle, one that appears or disappears,
pushes, pauses, the moving head, a solid obstacle (the plant FMU models no contact).
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from vic.controller import contract as controller_contract
from vic.controller.export import export, pack, xml_text
from vic.cosim import runner
from vic.errors import InputError
from vic.plant.export import export_plant
from vic.scenario import Scenario

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"  # libcosim's step annotation
COMPONENTS = {"controller": "resources/controller.fmu", "plant": "resources/plant.fmu"}
FMU_TYPE = "application/x-fmu-sharedlibrary"


def refuse_what_moves(scenario: Scenario) -> None:
    """InputError naming the first key of `scenario` a static SSP cannot carry."""
    where = f"{scenario.path}: export-system"
    for k, ob in enumerate(scenario.obstacles):
        key = f"obstacles[{k}]"
        if np.ptp(ob.waypoints[:, 1:], axis=0).max() > 0:
            raise InputError(f"{where}: {key} moves (velocity or waypoints): a system "
                             "carries static obstacles only (their place as a parameter)")
        if ob.appear > 0 or np.isfinite(ob.disappear):
            raise InputError(f"{where}: {key}.appear/disappear: a system carries obstacles "
                             "present the whole run")
        if ob.solid:
            raise InputError(f"{where}: {key}.solid: the plant FMU models no contact; make it a "
                             f"ghost sphere (--set {key}.solid=false)")
    for table, what in (("pushes", scenario.pushes), ("pauses", scenario.pauses)):
        if what:
            raise InputError(f"{where}: {table}[0]: a system carries no scripted {table}")
    if scenario.mouth_waypoints is not None:
        raise InputError(f"{where}: scene.mouth_waypoints: a system carries the mouth where "
                         "it is, not moving")


def _q(tag: str, ns: str = SSD) -> str:
    return f"{{{ns}}}{tag}"


def _connector(parent, name: str, kind: str, value=0.0) -> None:
    """A connector of `value`'s type (Real, Integer or Boolean)."""
    kind_of = "Boolean" if isinstance(value, bool) else "Integer" if isinstance(value, int) \
        else "Real"
    ET.SubElement(ET.SubElement(parent, _q("Connector"), name=name, kind=kind),
                  _q(kind_of, SSC))


def _scalar_names(name: str, count: int) -> list[str]:
    return [name] if count == 1 else [f"{name}[{k}]" for k in range(1, count + 1)]


def controller_values(scenario: Scenario) -> dict:
    """The controller's start values a run sets (its parameters, the static obstacles, the
    mouth), by scalar variable name: float, int or bool."""
    n = len(scenario.robot.joint_names)
    kinds = controller_contract.by_name(n)
    values = {}
    for name, value in runner.fmu_parameters(scenario).items():
        names = kinds[name].fmi2_names()
        for element, v in zip(names, np.atleast_1d(value)):
            values[element] = v.item() if isinstance(v, np.generic) else v
    for k, ob in enumerate(scenario.obstacles, start=1):
        for axis, v in zip("xyz", ob.centre(0.0)):
            values[f"obstacle[{k}].{axis}"] = float(v)
        values[f"obstacle[{k}].radius"] = float(ob.radius)
        values[f"obstacle[{k}].active"] = True
    return values


def _parameter_set(parent, values: dict) -> None:
    binding = ET.SubElement(ET.SubElement(parent, _q("ParameterBindings")),
                            _q("ParameterBinding"))
    holder = ET.SubElement(binding, _q("ParameterValues"))
    parameters = ET.SubElement(ET.SubElement(holder, _q("ParameterSet", SSV), version="1.0",
                                             name="scenario"), _q("Parameters", SSV))
    for name, value in values.items():
        parameter = ET.SubElement(parameters, _q("Parameter", SSV), name=name)
        if isinstance(value, bool):
            ET.SubElement(parameter, _q("Boolean", SSV), value="true" if value else "false")
        elif isinstance(value, int):
            ET.SubElement(parameter, _q("Integer", SSV), value=str(value))
        else:
            ET.SubElement(parameter, _q("Real", SSV), value=repr(float(value)))


def system_description(scenario: Scenario, q0: np.ndarray) -> str:
    """SystemStructure.ssd of the scenario's loop, the plant starting at q0 (N,) rad."""
    for prefix, ns in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("osp", OSP)):
        ET.register_namespace(prefix, ns)
    n = len(scenario.robot.joint_names)
    root = ET.Element(_q("SystemStructureDescription"), version="1.0", name=scenario.name,
                      generationTool="vic")
    system = ET.SubElement(root, _q("System"), name="loop",
                           description=scenario.description or scenario.name)
    elements = ET.SubElement(system, _q("Elements"))
    joints = _scalar_names("q", n) + _scalar_names("dq", n)
    torques = _scalar_names("tau", n)
    plant_values = {f"q0[{j + 1}]": float(q) for j, q in enumerate(q0)}
    plant_values |= {f"damping[{j + 1}]": scenario.joint_damping for j in range(n)}
    for name, (inputs, outputs, values) in {
            "controller": (joints, torques, controller_values(scenario)),
            "plant": (torques, joints, plant_values)}.items():
        component = ET.SubElement(elements, _q("Component"), name=name, type=FMU_TYPE,
                                  source=COMPONENTS[name])
        connectors = ET.SubElement(component, _q("Connectors"))
        for kind, names in (("input", inputs), ("output", outputs)):
            for connector in names:
                _connector(connectors, connector, kind)
        for connector, value in values.items():  # what the binding below sets, before the run
            _connector(connectors, connector, "parameter", value)
        _parameter_set(component, values)
    connections = ET.SubElement(system, _q("Connections"))
    for start, end, names in (("plant", "controller", joints), ("controller", "plant", torques)):
        for connector in names:
            ET.SubElement(connections, _q("Connection"), startElement=start,
                          startConnector=connector, endElement=end, endConnector=connector)
    experiment = ET.SubElement(root, _q("DefaultExperiment"), startTime="0.0",
                               stopTime=repr(scenario.duration))
    annotation = ET.SubElement(ET.SubElement(experiment, _q("Annotations")),
                               _q("Annotation", SSC), type="com.opensimulationplatform")
    ET.SubElement(ET.SubElement(annotation, _q("Algorithm", OSP)), _q("FixedStepAlgorithm", OSP),
                  baseStepSize=repr(scenario.step))
    return xml_text(root)


def fmpy_parameters(path: str | Path):
    """The archive's parameter sets as the one `fmpy.ssp.simulation.simulate_ssp` takes
    (`parameter_set=`: names prefixed with their component), which it does not read itself."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(str(path))
    return ParameterSet(parameters=[
        Parameter(name=f"{c.name}.{p.name}", type=p.type, value=p.value)
        for c in ssd.system.elements for b in c.parameterBindings for s in b.parameterValues
        for p in s.parameters])


def export_system(scenario: Scenario, out: str | Path, fmi: int = 3) -> Path:
    """Write the SSP of the scenario's loop to `out` (FMI `fmi` FMUs); return its path."""
    refuse_what_moves(scenario)
    with tempfile.TemporaryDirectory(prefix="vic-ssp-") as tmp:
        tmp = Path(tmp)
        schedule = runner.prepare_schedule(scenario, tmp / "schedule.vics")
        q0 = runner.start_configuration(scenario, schedule)
        controller = export(schedule, tmp / "controller.fmu", fmi, robot=scenario.robot,
                            scalar=True)
        plant = export_plant(tmp / "plant.fmu", fmi, scenario.robot, scalar=True,
                             stop_time=scenario.duration)
        files = {"SystemStructure.ssd": system_description(scenario, q0).encode(),
                 COMPONENTS["controller"]: controller.read_bytes(),
                 COMPONENTS["plant"]: plant.read_bytes()}
        return pack(out, files, scenario.inputs, "SSP")
