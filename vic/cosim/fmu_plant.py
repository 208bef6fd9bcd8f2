"""The plant FMU (vic.plant.export) as the runner sees it: the arm loaded through FMPy in
place of the PyBullet plant. A run steps it in C (vic.cosim.loop, on this object's value
arrays: `unit()`); `step()` makes the same three FMI calls from Python, on arrays allocated
once: set the inputs (tau, then the TCP's force and moment, contiguous in the FMU's real
array), doStep, get q and dq. Pushes at the TCP are its force and moment inputs
(vic.cosim.script.Script.wrench). Obstacles and the head are not bodies in it.
"""

from __future__ import annotations

import ctypes

import numpy as np
from fmpy.fmi1 import FMICallException

from vic.cosim.fmu import Messages, close, load
from vic.cosim.loop import Unit, unit
from vic.errors import RunError
from vic.plant import contract


class Report:
    """What one step applied (the runner's view of ArmPlant's StepReport)."""

    __slots__ = ("applied", "any_saturated")

    def __init__(self, applied: np.ndarray, any_saturated: bool):
        self.applied = applied  # (N,) N m, the torque after the peak-torque clip
        self.any_saturated = any_saturated


class FmuPlant:
    """One instance of the plant FMU at `path` (FMI `fmi`) of a robot with these peak torques
    (N,) N m, at rest at q0 (N,) rad, with viscous joint damping (N m s/rad), stepped by
    time_step s."""

    def __init__(self, path, fmi: int, q0, peak_torque, *, time_step: float,
                 joint_damping: float = 0.0):
        self.fmi, self.time_step, self._steps = fmi, time_step, 0
        self.messages = Messages()
        # an FMU file or the folder of an extracted one (vic.cosim.fmu.load)
        self._remove, _, self.fmu, self._log = load(path, fmi, "plant", self.messages,
                                                    "vic-plant-")
        q0 = np.asarray(q0, float)
        n = self.n_joints = len(q0)
        self.peak_torque = np.asarray(peak_torque, float)
        off = contract.offsets(n)
        try:
            self._set([off["q0"] + j for j in range(n)], q0)
            self._set([off["damping"] + j for j in range(n)], np.full(n, joint_damping))
            self.fmu.exitInitializationMode()
        except FMICallException:
            self.close()
            raise RunError("; ".join(self.messages) or "initialization failed") from None
        self._calls(off)

    def _refs(self, offsets) -> list[int]:
        """Value references of real-array elements: FMI 2's (the offsets), or FMI 3's, one
        per element (the binary answers those whichever interface its description names)."""
        return [int(o) + (contract.SCALAR_BASE if self.fmi == 3 else 0) for o in offsets]

    def _set(self, offsets, values) -> None:
        setter = self.fmu.setFloat64 if self.fmi == 3 else self.fmu.setReal
        setter(self._refs(offsets), [float(v) for v in values])

    def _calls(self, off: dict) -> None:
        n = self.n_joints
        c = ctypes.c_void_p(self.fmu.component)
        ins = self._refs(range(off["tau"], off["moment"] + 3))
        outs = self._refs(range(off["q"], off["dq"] + n))
        self._in_vr = (ctypes.c_uint32 * len(ins))(*ins)
        self._out_vr = (ctypes.c_uint32 * len(outs))(*outs)
        self._in = (ctypes.c_double * len(ins))()
        self._out = (ctypes.c_double * len(outs))()
        self.inputs = np.ctypeslib.as_array(self._in)  # tau (N), force (3), moment (3)
        self._tau, self._wrench, self._applied = self.inputs[:n], self.inputs[n:], np.empty(n)
        self.state = np.ctypeslib.as_array(self._out)  # q (N), dq (N)
        size, double = ctypes.c_size_t, ctypes.c_double
        n_in, n_out = size(len(ins)), size(len(outs))

        def raw(name):  # as vic.cosim.fmu: a fresh pointer without argtypes
            function = self.fmu.dll[name]
            function.restype = ctypes.c_int
            return function
        if self.fmi == 3:
            set_real, get_real, do_step = (raw(f"fmi3{f}") for f in ("SetFloat64", "GetFloat64",
                                                                     "DoStep"))
            pending = self._pending = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(),
                                       ctypes.c_double())
            step_args = (ctypes.c_bool(True), *[ctypes.byref(x) for x in pending])
            self._set_inputs = lambda: set_real(c, self._in_vr, n_in, self._in, n_in)
            self._get_state = lambda: get_real(c, self._out_vr, n_out, self._out, n_out)
        else:
            set_real, get_real, do_step = (raw(f"fmi2{f}") for f in ("SetReal", "GetReal",
                                                                     "DoStep"))
            step_args = (ctypes.c_int(1),)
            self._set_inputs = lambda: set_real(c, self._in_vr, n_in, self._in)
            self._get_state = lambda: get_real(c, self._out_vr, n_out, self._out)
        self._do_step = lambda t, h: do_step(c, double(t), double(h), *step_args)
        if self._get_state() > 1:
            self._fail("getting the state")

    @property
    def time(self) -> float:
        """Simulated time, s (counted in steps, as the PyBullet plant's)."""
        return self._steps * self.time_step

    def state_vector(self) -> np.ndarray:
        """(2N,) q then dq, rad and rad/s (a copy)."""
        return self.state.copy()

    def step(self, tau, wrench=None) -> Report:
        """Apply tau (N,) N m (clipped at the peak torques in the FMU) and the wrench at the
        TCP (6,) N and N m, force then moment (None: none; vic.cosim.script.Script.wrench
        gives a scenario's pushes), for one time step."""
        t = self.time
        self._tau[:] = tau
        self._wrench[:] = 0.0 if wrench is None else wrench
        if self._set_inputs() > 1 or self._do_step(t, self.time_step) > 1 \
                or self._get_state() > 1:
            self._fail("a step")
        self._steps += 1
        applied = self._applied  # the FMU's clip, redone here (minimum, maximum: cheap)
        np.minimum(np.maximum(self._tau, -self.peak_torque, out=applied), self.peak_torque,
                   out=applied)
        return Report(applied.copy(), applied.tobytes() != self._tau.tobytes())

    def unit(self) -> Unit:
        """This instance as vic.cosim.loop drives it, on the same value arrays."""
        return unit(self.fmu, self.fmi, (self._in_vr, self._in, self._out_vr, self._out))

    def refused(self, what: str) -> RunError:
        """The error of a refused call: what the FMU logged last, or `what` failed."""
        return RunError("the plant FMU: " + ("; ".join(list(self.messages)[-3:])
                                               or f"{what} failed"))

    def _fail(self, what: str):
        raise self.refused(what)

    def close(self) -> None:
        close(self.fmu, self._remove)
