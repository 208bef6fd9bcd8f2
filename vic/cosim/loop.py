"""The runner's step in C (vic/cosim/loop.c): the FMI calls of a step and its row in one
ctypes call, or a whole block of steps in one when the plant is the plant FMU.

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

LOOP = CSources("vic_loop", ("loop.c",), (), (), wrapped=False)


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
                ("near", c_double), ("solid_clearance", c_void_p), ("solid_part", c_void_p)]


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
    whose calls keep it (the PyBullet loop's calls of every step, between PyBullet's own,
    which keep it too: about 1 us a step less)."""
    path = str(build_binary(3, resources.path("vic.cosim"), LOOP))
    lib, per_step = ctypes.CDLL(path), ctypes.PyDLL(path)
    pointer = c_void_p
    lib.loop_block.argtypes = [pointer, c_longlong, c_size_t, *[pointer] * 6]
    lib.loop_block.restype = c_size_t
    lib.loop_inputs.argtypes = [pointer] * 6
    lib.loop_inputs.restype = None
    per_step.loop_pybullet.argtypes = [pointer, c_longlong, c_size_t, pointer]
    per_step.loop_exchange.argtypes = [pointer, c_longlong, c_int, pointer]
    per_step.loop_near.argtypes = [pointer, c_size_t]
    lib.loop_finish.argtypes = [pointer]
    for f in (per_step.loop_pybullet, per_step.loop_exchange, per_step.loop_near,
              lib.loop_finish):
        f.restype = c_int
    return lib, per_step


class Loop:
    """The step of a run in C: the controller `controller` (its Unit) and, if not None, the
    plant FMU `plant` (its Unit, peak torques (N,) N m); rows of layout `row`; state_at and
    tau_at: where q, dq start in the controller's real inputs and tau in its outputs;
    `coupling` one of vic.scenario.COUPLINGS. With the PyBullet plant and solid obstacles,
    `solids` is (clearance, radii (k,) m, near m): `near` then measures the arm's clearance
    from them (a vic.cosim.clearance.ArmClearance's, or None: not measured, every step may
    touch) and says whether it is below `near`."""

    def __init__(self, controller: Unit, plant: Unit | None, peak_torque, row: RowLayout, *,
                 state_at: int, tau_at: int, step: float, coupling: str, solids=None):
        n = row.n_joints
        self._peak = np.ascontiguousarray(peak_torque, float)
        self.held = np.zeros(n)  # Jacobi: the torque the plant steps on
        self.applied = np.zeros(n)  # the torque the plant applied (clipped) in the last step
        self.state = np.zeros(2 * n)  # pybullet_step: the joint state the caller read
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
        self.pybullet_step = functools.partial(self._per_step.loop_pybullet, self._ref)
        """pybullet_step(k, b, row): the controller's part of step k, the row b of the block
        of `inputs`, the plant stepped by the caller on `applied` after it, the joint state
        it read in `state` and `row` the address of the step's row (loop.c's
        loop_pybullet): 1 if the torque was clipped at the peak torques, 0 if not, -1 if
        the controller refused, -2 if the torque is not finite."""
        self.near = functools.partial(self._per_step.loop_near, self._ref)
        """near(b): after the plant's step of the block's row b, with its joint state read
        into `state`: 1 if the arm may touch a solid obstacle (its clearance from one is
        below `solids`' near, or not measured), else 0 (loop.c's loop_near)."""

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
               paused: np.ndarray, solid_centres: np.ndarray | None = None) -> None:
        """The scripted inputs pybullet_step takes its steps' from, as `block` takes them,
        and the solid obstacles' centres (n, k, 3) m, C-contiguous; they must live until
        the last of those steps."""
        self._lib.loop_inputs(self._ref, *(a.ctypes.data for a in (script, flags, changed,
                                                                    paused)),
                              None if solid_centres is None else solid_centres.ctypes.data)

    def exchange(self, k: int, paused: bool, row: int) -> bool:
        """Jacobi, after the plant's step k (loop.c's loop_exchange). False if refused."""
        return not self._per_step.loop_exchange(self._ref, k, paused, row)

    def finish(self) -> bool:
        """The controller's doStep still pending. False if refused."""
        return not self._lib.loop_finish(self._ref)
