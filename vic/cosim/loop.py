"""The runner's step in C (vic/cosim/loop.c): the FMI calls of a step and its row, a whole
block of steps in one ctypes call when the plant is the plant FMU, and with PyBullet the
steps between two of the scene's events in one call (vic/cosim/pybullet_steps.c), which
makes PyBullet's calls through Python's C API.

From Python each FMI call costs about 0.5 us of ctypes, and a step makes four to seven of
them besides copying its numbers into the row; in C the same calls cost nothing beyond the
units' own work. The helper calls the FMI functions of the libraries FMPy loaded, on the
value arrays of vic.cosim.fmu.FmuController and vic.cosim.fmu_plant.FmuPlant, with the same
values in the same order as the Python loop did: the rows are the same bit for bit.

The helper is compiled once per machine into vic's cache, as the FMUs are
(vic.controller.export.build_binary).
"""

from __future__ import annotations

import ctypes
import functools
from ctypes import c_double, c_int, c_longlong, c_size_t, c_void_p

import numpy as np

from vic import resources
from vic.controller.export import CSources, build_binary
from vic.cosim.row import RowLayout

LOOP = CSources("vic_loop", ("loop.c", "pybullet_steps.c"), (), ("loop.h",), wrapped=False,
                python=True)


class Unit(ctypes.Structure):
    """One FMU instance as loop.c drives it (its `Unit`)."""

    _fields_ = [("fmi", c_int), ("instance", c_void_p),
                *((f, c_void_p) for f in ("set_real", "get_real", "set_bool", "get_bool",
                                          "do_step")),
                *((f"{a}_vr", c_void_p) for a in ("real_in", "real_out", "bool_in", "bool_out")),
                *((f"n_{a}_vr", c_size_t) for a in ("real_in", "real_out", "bool_in", "bool_out")),
                *((a, c_void_p) for a in ("real_in", "real_out", "bool_in", "bool_out")),
                *((f"n_{a}", c_size_t) for a in ("real_in", "real_out", "bool_in", "bool_out"))]


class _Row(ctypes.Structure):
    _fields_ = [(f, c_size_t) for f in ("width", "state", "applied", "outputs", "saturated",
                                        "paused", "contact", "n_contact")]


class _Loop(ctypes.Structure):
    _fields_ = [("controller", Unit), ("plant", Unit), ("row", _Row), ("n_joints", c_size_t),
                ("state_at", c_size_t), ("tau_at", c_size_t), ("peak_torque", c_void_p),
                ("jacobi", c_int), ("from_zero", c_int), ("zeros", c_void_p),
                ("step", c_double), ("held", c_void_p),
                ("applied", c_void_p), ("pending", c_longlong), ("failed", c_int),
                *((f, c_void_p) for f in ("state", "script", "flags", "changed", "paused")),
                ("clipped", c_int), ("measure", c_void_p), ("arm", c_void_p),
                ("n_solid", c_size_t), ("solid_centres", c_void_p), ("solid_radii", c_void_p),
                ("near", c_double), ("solid_clearance", c_void_p), ("solid_part", c_void_p),
                ("events", c_void_p), ("damping", c_void_p), ("clipped_steps", c_longlong),
                ("contact_reads", c_longlong), ("ended", c_int)]

# Why pybullet_steps ended (loop.h): the block or an event, the controller's refusal, a
# torque that is not finite, a stopping signal.
EVENT, FAILED, NOT_FINITE, STOP = range(4)
BEFORE, AFTER = 1, 2  # a step's events (loop.h): Python acts before it, after it


def unit(fmu, fmi: int, real: tuple, bools: tuple = (None, None, None, None)) -> Unit:
    """The Unit of an FMPy-instantiated `fmu` (FMI `fmi`): `real` and `bools` are
    (input refs, inputs, output refs, outputs), ctypes arrays (Booleans: FMI 3 bool, FMI 2
    int), None where the unit has none."""
    names = {3: ("SetFloat64", "GetFloat64", "SetBoolean", "GetBoolean", "DoStep"),
             2: ("SetReal", "GetReal", "SetBoolean", "GetBoolean", "DoStep")}[fmi]
    functions = [ctypes.cast(fmu.dll[f"fmi{fmi}{name}"], c_void_p).value for name in names]
    u = Unit(fmi, fmu.component, *functions)
    for kind, (in_vr, ins, out_vr, outs) in (("real", real), ("bool", bools)):
        for way, refs, values in (("in", in_vr, ins), ("out", out_vr, outs)):
            if refs is not None:
                setattr(u, f"{kind}_{way}_vr", ctypes.addressof(refs))
                setattr(u, f"n_{kind}_{way}_vr", len(refs))
                setattr(u, f"{kind}_{way}", ctypes.addressof(values))
                setattr(u, f"n_{kind}_{way}", len(values))
    return u


@functools.cache
def library() -> tuple[ctypes.CDLL, ctypes.PyDLL]:
    """The helper, built (or taken from vic's cache) and loaded once per process, twice: as
    a CDLL, whose calls release the GIL (loop_block: a block of steps), and as a PyDLL,
    whose calls keep it (the PyBullet loop's, which calls PyBullet)."""
    path = str(build_binary(3, resources.path("vic.cosim"), LOOP))
    lib, per_step = ctypes.CDLL(path), ctypes.PyDLL(path)
    pointer = c_void_p
    lib.loop_block.argtypes = [pointer, c_longlong, c_size_t, *[pointer] * 6]
    lib.loop_block.restype = c_size_t
    lib.loop_inputs.argtypes = [pointer] * 7
    lib.loop_inputs.restype = None
    per_step.loop_pybullet_steps.argtypes = [pointer, ctypes.py_object, c_longlong, c_size_t,
                                             c_size_t, pointer]
    per_step.loop_pybullet_steps.restype = c_longlong
    lib.loop_finish.argtypes = [pointer]
    lib.loop_finish.restype = c_int
    return lib, per_step


class Loop:
    """The step of a run in C: the controller `controller` (its Unit) and, if not None, the
    plant FMU `plant` (its Unit, peak torques (N,) N m); rows of layout `row`; state_at and
    tau_at: where q, dq start in the controller's real inputs and tau in its outputs;
    `coupling` one of vic.scenario.COUPLINGS. With the PyBullet plant, `damping` (N,)
    N m s/rad is its joint damping (or None), and with solid obstacles `solids` is
    (clearance, radii (k,) m, near m): a step's contacts are read only where the arm's
    clearance from them (a vic.cosim.clearance.ArmClearance's, or None: not measured, every
    step may touch) is below `near` after it."""

    def __init__(self, controller: Unit, plant: Unit | None, peak_torque, row: RowLayout, *,
                 state_at: int, tau_at: int, step: float, coupling: str, damping=None,
                 solids=None):
        n = row.n_joints
        self._peak = np.ascontiguousarray(peak_torque, float)
        self.held = np.zeros(n)  # Jacobi: the torque the plant steps on
        self.applied = np.zeros(n)  # the torque the plant applied (clipped) in the last step
        self.state = np.zeros(2 * n)  # PyBullet: the joint state read after the last step
        self._zeros = np.zeros(2 * n)
        fields = _Row(row.width, *(row[name].start for name in ("q", "applied")),
                      row.outputs.start, row["saturated"].start, row["paused"].start,
                      row["contact"].start, row["contact"].stop - row["contact"].start)
        self._c = _Loop(controller, plant if plant is not None else Unit(), fields, n,
                        state_at, tau_at, self._peak.ctypes.data,
                        int(coupling.startswith("jacobi")), int(coupling == "jacobi-from-zero"),
                        self._zeros.ctypes.data, step,
                        self.held.ctypes.data, self.applied.ctypes.data, -1, 0,
                        self.state.ctypes.data)
        if damping is not None:
            self._damping = np.ascontiguousarray(damping, float)
            self._c.damping = self._damping.ctypes.data
        self._solids = solids  # the clearance's struct lives as long as the loop
        if solids is not None:
            clearance, radii, near = solids
            self._solid_radii = np.ascontiguousarray(radii, float)
            self._solid_work = np.empty(len(radii)), np.empty(len(radii), np.int64)
            self._c.n_solid, self._c.near = len(radii), near
            self._c.solid_radii = self._solid_radii.ctypes.data
            self._c.solid_clearance, self._c.solid_part = (a.ctypes.data
                                                           for a in self._solid_work)
            if clearance is not None:
                self._c.measure, self._c.arm = clearance.c_measure()
        self._lib, self._per_step = library()
        self._ref = ctypes.addressof(self._c)

    def pybullet_steps(self, calls: tuple, first: int, b: int, rows: np.ndarray) -> int:
        """Steps first + b onward with the PyBullet plant (rows b.. of the block of `inputs`),
        a row each into `rows` (n, width, C-contiguous), until the block's end, an event
        (BEFORE the next step, AFTER this one), a refusal or a signal in the run's
        StopRequest (`ended` says which). `calls`: vic.plant.arm.ArmPlant.stepping_calls
        and the StopRequest. The steps done (PyBullet's errors and signal handlers' raise)."""
        return self._per_step.loop_pybullet_steps(self._ref, calls, first, b, len(rows),
                                                  rows.ctypes.data)

    @property
    def ended(self) -> int:
        """Why the last pybullet_steps ended: EVENT, FAILED, NOT_FINITE or STOP."""
        return self._c.ended

    @property
    def clipped_steps(self) -> int:
        """PyBullet: the steps of the last pybullet_steps whose torque was clipped at the
        peak torques."""
        return self._c.clipped_steps

    @property
    def contact_reads(self) -> int:
        """PyBullet: the solid obstacles' contacts read so far (one per obstacle and step)."""
        return self._c.contact_reads

    @property
    def failed(self) -> str:
        """Which unit refused the last call: "controller", "plant" or ""."""
        return ("", "controller", "plant")[self._c.failed]

    def block(self, first: int, script: np.ndarray, flags: np.ndarray, changed: np.ndarray,
              paused: np.ndarray, wrench: np.ndarray | None, rows: np.ndarray) -> int:
        """Steps first .. first + len(rows) - 1 with the plant FMU, a row each into `rows`
        (n, width); script (>= n, controller real inputs), flags (>= n, its Boolean inputs)
        as uint8, changed and paused (>= n) uint8, wrench (>= n, 6) N and N m or None, all
        C-contiguous. The steps done: n, or fewer if a unit refused (`failed`)."""
        return self._lib.loop_block(self._ref, first, len(rows), script.ctypes.data,
                                    flags.ctypes.data, changed.ctypes.data, paused.ctypes.data,
                                    None if wrench is None else wrench.ctypes.data,
                                    rows.ctypes.data)

    def inputs(self, script: np.ndarray, flags: np.ndarray, changed: np.ndarray,
               paused: np.ndarray, solid_centres: np.ndarray | None = None,
               events: np.ndarray | None = None) -> None:
        """The scripted inputs pybullet_steps takes its steps' from, as `block` takes them,
        the solid obstacles' centres (n, k, 3) m and the steps' events (n,) uint8 (BEFORE,
        AFTER bits), C-contiguous; they must live until the last of those steps."""
        self._lib.loop_inputs(self._ref, *(a.ctypes.data for a in (script, flags, changed,
                                                                    paused)),
                              *(None if a is None else a.ctypes.data
                                for a in (solid_centres, events)))

    def finish(self) -> bool:
        """The controller's doStep still pending. False if refused."""
        return not self._lib.loop_finish(self._ref)
