"""`vic-run export-system`: the whole loop as an SSP 1.0 archive, schema-valid, run by three
third-party masters (libcosim, ecos, FMPy) and compared with vic's own runner on the plant FMU
with the masters' Jacobi coupling; and what cannot be exported, refused."""

import ctypes.util
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd

from vic.logs.reader import read
from vic.scenario import load
from vic.workflows.run import run
from vic.workflows.system import OSP, SSD, fmpy_parameters

pytestmark = pytest.mark.skipif(not shutil.which("cc"), reason="needs a C compiler")
JACOBI = ['plant.kind="fmu"', 'plant.coupling="jacobi"']


def _vic_run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "vic", *args], capture_output=True, text=True,
                          cwd=cwd)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """give_water as SSPs (FMI 2 and 3), and vic's run of it on the plant FMU, Jacobi."""
    tmp = tmp_path_factory.mktemp("ssp")
    for fmi in ("2", "3"):
        done = _vic_run("export-system", "give_water", "-o", f"loop{fmi}.ssp", "--fmi", fmi,
                        cwd=tmp)
        assert done.returncode == 0, done.stderr
    summary = run(load("give_water", JACOBI), output=tmp / "vic.mcap")
    assert summary.stop_reason == "completed"
    return tmp, read(tmp / "vic.mcap")


def _last_state(log) -> tuple[float, np.ndarray]:
    """The time (s) and joint angles (N,) of the log's last row: the state before the last step."""
    return float(log.t[-1]), log.q[-1]


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_the_archive_is_schema_valid_and_wires_the_loop(exported, fmi):
    tmp, log = exported
    path = tmp / f"loop{fmi}.ssp"
    with zipfile.ZipFile(path) as archive:
        assert set(archive.namelist()) == {"SystemStructure.ssd", "resources/controller.fmu",
                                           "resources/plant.fmu"}
        root = ET.fromstring(archive.read("SystemStructure.ssd"))
    ssd = read_ssd(str(path), validate=True)  # against the SSP 1.0 schema
    assert [c.name for c in ssd.system.elements] == ["controller", "plant"]
    wires = {(c.startElement, c.startConnector, c.endElement) for c in ssd.system.connections}
    assert len(wires) == 3 * 7
    assert ("plant", "q[1]", "controller") in wires and ("controller", "tau[7]", "plant") in wires
    experiment = root.find(f"{{{SSD}}}DefaultExperiment")
    assert float(experiment.get("stopTime")) == 11.0
    assert float(experiment.find(f".//{{{OSP}}}FixedStepAlgorithm").get("baseStepSize")) == 1e-3
    plant = ssd.system.elements[1]
    values = {p.name: p.value for b in plant.parameterBindings for s in b.parameterValues
              for p in s.parameters}
    assert np.allclose([float(values[f"q0[{j}]"]) for j in range(1, 8)], log.q[0], atol=1e-15)


def _ecos_library() -> bool:
    return ctypes.util.find_library("tbb") is not None  # libtbb.so.12, which ecos links


@pytest.mark.parametrize("fmi", ["2", "3"])
def test_ecos_runs_it_as_vics_jacobi_runner(exported, fmi):
    """ecos steps every FMU on the values exchanged after the last step: vic's runner with
    [plant] coupling = "jacobi" gives the same joint angles (measured: bit for bit)."""
    if not _ecos_library():
        pytest.skip("ecos needs libtbb12 (Debian's libtbb12; .ci/run installs it)")
    ecospy = pytest.importorskip("ecospy")
    tmp, log = exported
    t, q = _last_state(log)
    sim = ecospy.EcosSimulation(ssp_path=str(tmp / f"loop{fmi}.ssp"), step_size=1e-3)
    middle = len(log.t) // 2  # the glass at the mouth, far from the start
    try:
        sim.init(parameter_set="scenario")  # the archive's parameter set: the scenario's values
        states = {}
        for k in (middle, len(log.t) - 1):
            sim.step(k - int(round(sim.get_time() / 1e-3)))
            states[k] = np.array([sim.get_real(f"plant::q[{j}]") for j in range(1, 8)])
        assert sim.get_time() == pytest.approx(t)
    finally:
        sim.terminate()
        sim.free()
    assert np.abs(states[len(log.t) - 1] - q).max() < 1e-6  # (the issue asks 1e-3)
    assert np.abs(states[middle] - log.q[middle]).max() < 1e-6
    assert np.abs(log.q[middle] - log.q[0]).max() > 0.1  # it moved


def test_libcosim_runs_the_fmi2_archive_as_vics_jacobi_runner(exported, tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver

    folder, log = exported
    t, q = _last_state(log)
    with zipfile.ZipFile(folder / "loop2.ssp") as archive:
        archive.extractall(tmp_path)
    execution = CosimExecution.from_ssp_file(ssp_path=str(tmp_path), step_size=int(1e6))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    plant = execution.slave_index_from_instance_name("plant")
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(plant)}
    assert execution.simulate_until(target_time=round(t * 1e9))
    theirs = np.array(observer.last_real_values(plant, [refs[f"q[{j}]"] for j in range(1, 8)]))
    assert np.abs(theirs - q).max() < 1e-6  # (the issue asks 1e-3)


def test_fmpy_runs_the_fmi2_archive_as_vics_jacobi_from_zero_runner(exported, tmp_path):
    """FMPy's simulate_ssp is Jacobi too, but its connectors start at 0: the controller's
    first step is given q = 0 and answers with its peak torques, a kick the loop recovers
    from (docs/ssp.md). vic's runner with [plant] coupling = "jacobi-from-zero" starts the
    same way and gives FMPy's joint angles; from the start state (vic's "jacobi") the wrist
    ends 3e-2 rad away."""
    from fmpy.ssp.simulation import simulate_ssp

    tmp, log = exported
    rows = simulate_ssp(str(tmp / "loop2.ssp"), stop_time=11.0, step_size=1e-3,
                        parameter_set=fmpy_parameters(tmp / "loop2.ssp"))
    tau = np.array([rows[f"controller.tau[{j}]"][0] for j in range(1, 8)])
    peak = np.array(load("give_water").robot.torque_limits)
    assert np.allclose(np.abs(tau), peak)  # q = 0 at the first step: the peak torques
    summary = run(load("give_water", ['plant.kind="fmu"', 'plant.coupling="jacobi-from-zero"']),
                  fmi=2, output=tmp_path / "zero.mcap")
    assert summary.stop_reason == "completed"
    ours = read(tmp_path / "zero.mcap")
    # row k holds the values after step k: the state at the time of the log's row k + 1
    for k in (len(ours.t) // 2, len(ours.t) - 1):
        theirs = np.array([rows[f"plant.q[{j}]"][k - 1] for j in range(1, 8)])
        assert np.abs(theirs - ours.q[k]).max() < 1e-6  # (the issue asks 1e-3)
    assert np.abs(ours.q[-1] - log.q[-1]).max() > 1e-3  # the start matters


@pytest.mark.parametrize("scenario, sets, key", [
    ("one_obstacle", [], "obstacles[0].solid"),
    ("moving_obstacle", ["obstacles[0].solid=false"], "obstacles[0] moves"),
    ("push", [], "pushes[0]"),
    ("head_moves", [], "scene.mouth_waypoints"),
])
def test_what_a_static_system_cannot_carry_is_refused(tmp_path, scenario, sets, key):
    args = [a for s in sets for a in ("--set", s)]
    done = _vic_run("export-system", scenario, "-o", "x.ssp", *args, cwd=tmp_path)
    assert done.returncode == 2 and key in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "x.ssp").exists()
