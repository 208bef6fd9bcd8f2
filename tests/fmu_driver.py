"""Drive the controller FMU through FMPy, FMI 3 or FMI 2, by variable name."""

from __future__ import annotations

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback

from vic.controller.contract import variables

COUNT = {v.name: v.count for v in variables()}
TYPE = {v.name: v.type for v in variables()}


class Driver:
    """One FMU instance; set/get by the FMI 3 base names for both FMI versions."""

    def __init__(self, path, fmi: int, name: str = "instance", unzipped: str | None = None):
        self.fmi = fmi
        self.md = read_model_description(path)
        self.dir = unzipped or extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []
        if fmi == 3:
            self.fmu = FMU3Slave(guid=self.md.instantiationToken, unzipDirectory=self.dir,
                                 modelIdentifier="vic_controller", instanceName=name)

            def log(env, status, category, message):
                self.messages.append((status, category.decode(), message.decode()))
            self._log = fmi3LogMessageCallback(log)
            self.fmu.instantiate(loggingOn=True, logMessage=self._log)
        else:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                                 modelIdentifier="vic_controller", instanceName=name)

            def log(env, instance, status, category, message):
                self.messages.append((status, category.decode(), message.decode()))
            self._log = fmi2CallbackLoggerTYPE(log)
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = self._log
            callbacks.allocateMemory = defaultCallbacks.allocateMemory
            callbacks.freeMemory = defaultCallbacks.freeMemory
            self.fmu.instantiate(loggingOn=True, callbacks=callbacks)
        self.time = 0.0

    def _vrs(self, name):
        if self.fmi == 3:
            return [self.vr[name]]
        var = next(v for v in variables() if v.name == name)
        return [self.vr[n] for n in var.fmi2_names()]

    def set(self, name, values):
        values = list(np.atleast_1d(values)) if TYPE[name] != "String" else [values]
        kind = TYPE[name]
        if self.fmi == 3:
            setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32,
                      "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[kind]
        else:
            setter = {"Float64": self.fmu.setReal, "Int32": self.fmu.setInteger,
                      "Boolean": self.fmu.setBoolean, "String": self.fmu.setString}[kind]
        if kind == "Boolean":
            values = [bool(v) for v in values]
        elif kind == "Int32":
            values = [int(v) for v in values]
        elif kind == "Float64":
            values = [float(v) for v in values]
        setter(self._vrs(name), values)

    def get(self, name) -> np.ndarray:
        if name == "wrench":  # the law's wrench: the outputs force, then moment
            return np.concatenate([self.get("force"), self.get("moment")])
        kind = TYPE[name]
        if self.fmi == 3:
            getter = {"Float64": self.fmu.getFloat64, "Int32": self.fmu.getInt32,
                      "Boolean": self.fmu.getBoolean}[kind]
            return np.array(getter(self._vrs(name), nValues=COUNT[name]))
        getter = {"Float64": self.fmu.getReal, "Int32": self.fmu.getInteger,
                  "Boolean": self.fmu.getBoolean}[kind]
        return np.array(getter(self._vrs(name)))

    def initialize(self, **parameters):
        if self.fmi == 3:
            self.fmu.enterInitializationMode()
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.exitInitializationMode()
        return self

    def step(self, h: float):
        self.fmu.doStep(self.time, h)
        self.time += h

    def dtau(self, known: str, seed) -> np.ndarray:
        """Directional derivative of tau along `seed` of the input `known` (q or dq)."""
        if self.fmi == 3:
            return np.array(self.fmu.getDirectionalDerivative(
                [self.vr["tau"]], [self.vr[known]], list(seed), 7))
        return np.array(self.fmu.getDirectionalDerivative(self._vrs("tau"), self._vrs(known),
                                                          list(seed)))

    # FMU states, by the FMI 3 names for both versions
    def get_state(self):
        return self.fmu.getFMUState() if self.fmi == 3 else self.fmu.getFMUstate()

    def set_state(self, state) -> None:
        (self.fmu.setFMUState if self.fmi == 3 else self.fmu.setFMUstate)(state)

    def serialize(self, state) -> bytes:
        return bytes(self.fmu.serializeFMUState(state) if self.fmi == 3
                     else self.fmu.serializeFMUstate(state))

    def deserialize(self, blob: bytes):
        return (self.fmu.deserializeFMUState if self.fmi == 3
                else self.fmu.deSerializeFMUstate)(blob)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
