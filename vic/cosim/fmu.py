"""The controller FMU as the runner sees it, loaded and driven by FMPy (FMI 3 or 2).

A step costs four FMI calls: set the Float64 inputs, get the Float64 outputs, get
`saturated`, and doStep; the Boolean inputs are set only when they change. The calls go
straight to the FMU library FMPy loaded, on arrays allocated once. The inputs and
outputs of each type are contiguous in the FMU's value arrays (vic/controller/contract.py),
so one call moves all of them.
"""

from __future__ import annotations

import collections
import ctypes
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback

from vic.controller import contract
from vic.cosim.loop import Unit, unit
from vic.errors import RunError

MESSAGES_KEPT = 100  # the FMU's latest log messages; older ones are counted, not kept


def _names(causality: str, kind: str, n: int) -> tuple[str, ...]:
    return tuple(v.name for v in contract.by_name(n).values() if v.causality == causality
                 and v.type == kind)


def _span(names, n: int) -> tuple[int, int]:
    off, count = contract.offsets(n), contract.by_name(n)
    start = off[names[0]]
    end = start + sum(count[name].count for name in names)
    assert end == off[names[-1]] + count[names[-1]].count, "variables must be contiguous"
    return start, end


def _slices(names, n: int) -> dict[str, slice]:
    count, out, start = contract.by_name(n), {}, 0
    for name in names:
        out[name] = slice(start, start + count[name].count)
        start += count[name].count
    return out


def joint_count(md) -> int:
    """The joints of the controller FMU whose model description is `md` (the input q)."""
    for v in md.modelVariables:
        if v.name == "q":  # FMI 3: one array
            return int(v.dimensions[0].start)
    return sum(v.name.startswith("q[") for v in md.modelVariables)  # FMI 2: its elements


# FMPy objects of FMUs in folders kept between runs (a sweep's), their libraries loaded and
# their functions looked up (FMPy does that per object: 10 ms), free for a new instance; and
# their model descriptions, read once (5 ms each).
_SPARE: dict[tuple, list] = collections.defaultdict(list)
_DESCRIPTIONS: dict[str, object] = {}


def model_description(folder: str, kept: bool):
    """FMPy's reading of the model description of the FMU extracted into `folder`; of a kept
    folder, read once per process."""
    if not kept:
        return read_model_description(folder)
    key = str(Path(folder).resolve())
    if key not in _DESCRIPTIONS:
        _DESCRIPTIONS[key] = read_model_description(folder)
    return _DESCRIPTIONS[key]


def instantiate(md, folder: str, fmi: int, name: str, messages: Messages, kept: bool = False):
    """An FMU (FMI `fmi`, extracted into `folder`, model description `md`) instantiated as
    `name` at t = 0 and in initialization mode, its log messages into `messages`; with the
    logger callback, which must be kept alive as long as the FMU. `kept`: the folder stays
    after the run, so the library loaded for it may serve the next instance (close())."""
    kwargs = dict(unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    key = (str(Path(folder).resolve()), fmi, kwargs["modelIdentifier"], name)
    spare = _SPARE[key] if kept else []
    if fmi == 3:
        fmu = spare.pop() if spare else FMU3Slave(guid=md.instantiationToken, **kwargs)
        log = fmi3LogMessageCallback(lambda env, status, cat, msg: messages.append(msg.decode()))
        fmu.instantiate(loggingOn=True, logMessage=log)
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu = spare.pop() if spare else FMU2Slave(guid=md.guid, **kwargs)
        log = fmi2CallbackLoggerTYPE(lambda env, n, status, cat, msg:
                                     messages.append(msg.decode()))
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = log
        callbacks.allocateMemory = defaultCallbacks.allocateMemory
        callbacks.freeMemory = defaultCallbacks.freeMemory
        fmu.instantiate(loggingOn=True, callbacks=callbacks)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    fmu.vic_spare_key = key if kept else None
    return fmu, log


def load(path, fmi: int, name: str, messages: Messages, prefix: str):
    """The FMU at `path` instantiated as `name` (instantiate): an FMU file, extracted into a
    temporary folder removed at close, or the folder of an extracted one, used as it is (a
    sweep's runs share one: its library and model description serve the next instance).
    Returns the folder to remove at close (None: a kept one), the model description, the
    FMU and its logger callback."""
    kept = Path(path).is_dir()
    folder = str(path) if kept else extract(str(path), unzipdir=tempfile.mkdtemp(prefix=prefix))
    md = model_description(folder, kept=kept)
    fmu, log = instantiate(md, folder, fmi, name, messages, kept=kept)
    return None if kept else folder, md, fmu, log


def close(fmu, folder: str | None) -> None:
    """Terminate and free an instantiated FMU; remove the folder it was extracted into, or
    (a kept folder: None) keep its library loaded for the next instance."""
    try:
        fmu.terminate()
    except FMICallException:
        pass
    if folder is None and fmu.vic_spare_key is not None:
        free = fmu.fmi3FreeInstance if isinstance(fmu, FMU3Slave) else fmu.fmi2FreeInstance
        free(fmu.component)
        fmu.component = None
        _SPARE[fmu.vic_spare_key].append(fmu)
        return
    fmu.freeInstance()
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)


class ControllerError(RunError):
    """The FMU refused a call; the message holds what it logged."""


class Messages(collections.deque):
    """The FMU's log messages: the latest MESSAGES_KEPT, and a count of the older ones."""

    def __init__(self):
        super().__init__(maxlen=MESSAGES_KEPT)
        self.dropped = 0

    def append(self, message: str) -> None:
        self.dropped += len(self) == self.maxlen
        super().append(message)


class FmuController:
    """One instance of the controller FMU. `inputs` and `bools` are numpy views to fill before
    `evaluate()`; `outputs` (and `saturated`) hold the results, sliced by `out(name)`."""

    def __init__(self, path, fmi: int, parameters: dict):
        """`path`: an FMU file or the folder of an extracted one (load)."""
        self.fmi = fmi
        self.messages = Messages()
        self._remove, md, self.fmu, self._log = load(path, fmi, "controller", self.messages,
                                                     "vic-fmu-")
        self.n_joints = joint_count(md)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        names = (lambda group: [vr[n] for n in group]) if fmi == 3 else None
        try:
            self._set_parameters(vr, parameters)
            self.fmu.exitInitializationMode()
        except FMICallException:
            self.close()  # the instance freed, the folder it was extracted into removed
            raise ControllerError("; ".join(self.messages) or "initialization failed") from None
        self._calls(names, vr)

    def _set_parameters(self, vr, parameters: dict) -> None:
        kinds = contract.by_name(self.n_joints)
        for name, value in parameters.items():
            var = kinds[name]
            values = list(np.atleast_1d(value)) if var.type != "String" else [value]
            if self.fmi == 3:
                refs = [vr[name]]
                setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32,
                          "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[var.type]
            else:
                refs = [vr[n] for n in var.fmi2_names()]
                setter = {"Float64": self.fmu.setReal, "Int32": self.fmu.setInteger,
                          "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[var.type]
            cast = {"Float64": float, "Int32": int, "Boolean": bool, "String": str}[var.type]
            setter(refs, [cast(v) for v in values])

    def _calls(self, names, vr) -> None:
        n = self.n_joints
        real_in, bool_in = _names("input", "Float64", n), _names("input", "Boolean", n)
        real_out = _names("output", "Float64", n)
        in_lo, in_hi = _span(real_in, n)
        out_lo, out_hi = _span(real_out, n)
        b_lo, b_hi = _span(bool_in, n)
        if self.fmi == 3:
            refs = lambda group: names(group)  # noqa: E731
        else:
            refs = lambda group: list(range(*_span(group, n)))  # noqa: E731
        vr_type = ctypes.c_uint32
        def array(kind, values):  # noqa: E306
            return (kind * len(values))(*values)
        self._in_vr, self._out_vr = array(vr_type, refs(real_in)), array(vr_type, refs(real_out))
        self._b_vr = array(vr_type, refs(bool_in))
        self._sat_vr = array(vr_type, refs(_names("output", "Boolean", n)))
        self._in = (ctypes.c_double * (in_hi - in_lo))()
        self._out = (ctypes.c_double * (out_hi - out_lo))()
        bool_type = ctypes.c_bool if self.fmi == 3 else ctypes.c_int
        self._b = (bool_type * (b_hi - b_lo))()
        self._sat = (bool_type * 1)()
        self.inputs = np.ctypeslib.as_array(self._in)
        lo, hi = _span(("q", "dq"), n)
        self.state_at = lo - in_lo  # where q then dq start in `inputs`
        self.joint_state = self.inputs[lo - in_lo:hi - in_lo]  # (2N,) q then dq, one copy a step
        self.outputs = np.ctypeslib.as_array(self._out)
        self.bools = np.ctypeslib.as_array(self._b)
        self._slices = _slices(real_out, n)
        self.tau_at = self._slices["tau"].start  # where tau starts in `outputs`
        self.input_index = _slices(real_in, n)  # name -> slice of `inputs`
        self.flag_index = _slices(bool_in, n)  # name -> slice of `bools`
        # The step's calls go to fresh ctypes pointers into the FMU's library, without
        # argtypes, on arguments converted to ctypes once here: that halves ctypes' cost per
        # call (about 0.5 us instead of 1 us). Without argtypes ctypes checks nothing, so
        # every argument below is already of the C type the FMI header declares.
        def raw(name):
            function = self.fmu.dll[name]  # indexing makes a new pointer; FMPy's keeps its argtypes
            function.restype = ctypes.c_int
            return function
        c = ctypes.c_void_p(self.fmu.component)
        size = ctypes.c_size_t
        # FMI 3: a count of value references and a count of values (its arrays hold several);
        # FMI 2: one value per reference
        r_in, r_out, r_b = (size(len(a)) for a in (self._in_vr, self._out_vr, self._b_vr))
        n_in, n_out, n_b, one = (size(len(a)) for a in (self._in, self._out, self._b, self._sat))
        if self.fmi == 3:
            set_real, set_bool = raw("fmi3SetFloat64"), raw("fmi3SetBoolean")
            get_real, get_bool, do_step = raw("fmi3GetFloat64"), raw("fmi3GetBoolean"), raw("fmi3DoStep")
            p = self._pending = (ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double())
            step_args = (ctypes.c_bool(True), *[ctypes.byref(x) for x in p])
            self._set_real = lambda: set_real(c, self._in_vr, r_in, self._in, n_in)
            self._set_bool = lambda: set_bool(c, self._b_vr, r_b, self._b, n_b)
            self._get_real = lambda: get_real(c, self._out_vr, r_out, self._out, n_out)
            self._get_sat = lambda: get_bool(c, self._sat_vr, one, self._sat, one)
        else:
            set_real, set_bool = raw("fmi2SetReal"), raw("fmi2SetBoolean")
            get_real, get_bool, do_step = raw("fmi2GetReal"), raw("fmi2GetBoolean"), raw("fmi2DoStep")
            step_args = (ctypes.c_int(1),)  # fmi2True
            self._set_real = lambda: set_real(c, self._in_vr, r_in, self._in)
            self._set_bool = lambda: set_bool(c, self._b_vr, r_b, self._b)
            self._get_real = lambda: get_real(c, self._out_vr, r_out, self._out)
            self._get_sat = lambda: get_bool(c, self._sat_vr, one, self._sat)
        double = ctypes.c_double
        self._do_step = lambda t, h: do_step(c, double(t), double(h), *step_args)

    def input(self, name: str) -> np.ndarray:
        """Writable view of a Float64 input in `inputs`."""
        return self.inputs[self.input_index[name]]

    def flag(self, name: str) -> np.ndarray:
        """Writable view of a Boolean input in `bools`."""
        return self.bools[self.flag_index[name]]

    def out(self, name: str) -> np.ndarray:
        return self.outputs[self._slices[name]]

    @property
    def saturated(self) -> bool:
        return bool(self._sat[0])

    def evaluate(self, bools_changed: bool = True) -> None:
        """Send the inputs (the Booleans only if `bools_changed`) and read the outputs."""
        if self._set_real() > 1 or (bools_changed and self._set_bool() > 1) \
                or self._get_real() > 1 or self._get_sat() > 1:  # worse than a warning
            self._fail("an FMU call")

    def do_step(self, time: float, step: float) -> None:
        if self._do_step(time, step) > 1:
            self._fail("doStep")

    def unit(self) -> Unit:
        """This instance as vic.cosim.loop drives it, on the same value arrays."""
        return unit(self.fmu, self.fmi, (self._in_vr, self._in, self._out_vr, self._out),
                    (self._b_vr, self._b, self._sat_vr, self._sat))

    def refused(self, what: str) -> ControllerError:
        """The error of a refused call: what the FMU logged last, or `what` failed."""
        return ControllerError("; ".join(list(self.messages)[-3:]) or f"{what} failed")

    def _fail(self, what: str):
        raise self.refused(what)

    def close(self) -> None:
        close(self.fmu, self._remove)
