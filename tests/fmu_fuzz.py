"""Random FMI call sequences against the binary of the controller FMU or of the plant FMU, each
in a forked child, so that a crash or a hang is seen from outside (tests/test_fmu_fuzz.py).

Any function in any state, with values such as NaN, inf, 1e308, out-of-range integers, long
or odd strings, NULL arrays, and serialized states cut short or with flipped bytes. Every call
may return an error status; none may crash, hang or (under AddressSanitizer and UBSan) touch
memory it does not own. Under the sanitizers:

    python tests/fmu_fuzz.py --sanitize [--fmu controller|plant] [--fmi 2|3] [--sequences N]
                             [--seed S]

builds the binary with -fsanitize=address,undefined and reruns itself with the sanitizer
runtime preloaded (docs/fmu.md gives the result).
"""

from __future__ import annotations

import ctypes
import os
import random
import signal
import subprocess
import sys
import tempfile
import zipfile
from ctypes import (CFUNCTYPE, POINTER, c_bool, c_char_p, c_double, c_int, c_int32, c_size_t,
                    c_uint32, c_void_p)
from pathlib import Path

from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

from vic.controller import contract
from vic.plant import contract as plant_contract

HANG_SECONDS = 10
REALS = (0.0, -0.0, 1.0, -2.5, 1e-3, 1e308, -1e308, float("inf"), float("-inf"), float("nan"))
INTS = (0, 1, 2, -1, 3, 5, 2**31 - 1, -(2**31))
STRINGS = (b"", b"x" * 5000, b"\xff\xfe\x00odd", b"/nonexistent/schedule.vics", None,
           "résumé ☃".encode())


def _values(rng: random.Random, pool, n: int) -> list:
    return [rng.choice(pool) if rng.random() < 0.7 else rng.uniform(-10, 10)
            if isinstance(pool[0], float) else rng.choice(pool) for _ in range(n)]


class Target:
    """What the fuzz knows of an FMU: its token and its value references by type (FMI 2: the
    offsets; FMI 3: each variable's, with its element count)."""

    def __init__(self, name: str):
        self.name = name
        if name == "controller":
            self.token = contract.token()
            self.fmi2 = {kind: list(range(contract_sizes(kind)))
                         for kind in ("Float64", "Int32", "Boolean")} | {"String": [0]}
            self.count = {contract.fmi3_value_reference(k): v.count
                          for k, v in enumerate(contract.variables())}
            self.fmi3 = {}
            for k, v in enumerate(contract.variables()):
                self.fmi3.setdefault(v.type, []).append(contract.fmi3_value_reference(k))
        else:  # the plant: Float64 only; the other types' calls are tried with made-up refs
            size = sum(v.count for v in plant_contract.variables())
            self.token = plant_contract.token()
            none = {"Int32": [0, 1], "Boolean": [0, 1], "String": [0]}
            self.fmi2 = {"Float64": list(range(size))} | none
            scalars = [plant_contract.SCALAR_BASE + k for k in range(size)]
            self.count = {plant_contract.fmi3_value_reference(k): v.count
                          for k, v in enumerate(plant_contract.variables())}
            self.fmi3 = {"Float64": [*self.count, *scalars]} | none


class Fuzzer:
    """One instance's random calls; subclasses know the FMI version's functions."""

    def __init__(self, library: ctypes.CDLL, resources: str, rng: random.Random,
                 target: Target):
        self.lib, self.resources, self.rng, self.target = library, resources, rng, target
        self.states: list[c_void_p] = []
        self.blobs: list[bytes] = []
        self.instance = None

    def vrs(self, kind: str, n: int) -> list[int]:
        valid = self.valid[kind]
        return [self.rng.choice(valid) if self.rng.random() < 0.85
                else self.rng.choice((10_000, 2**32 - 1, 0)) for _ in range(n)]

    def blob(self) -> bytes:
        if not self.blobs or self.rng.random() < 0.1:
            return bytes(self.rng.getrandbits(8) for _ in range(self.rng.choice((0, 8, 64))))
        data = bytearray(self.rng.choice(self.blobs))
        how = self.rng.random()
        if how < 0.3 and data:
            del data[self.rng.randrange(len(data)):]  # cut short
        elif how < 0.8 and data:
            for _ in range(self.rng.randint(1, 8)):  # flipped bytes
                data[self.rng.randrange(len(data))] ^= 1 << self.rng.randrange(8)
        return bytes(data)

    NAMES: dict = {}  # the FMI version's name of each state function

    def f(self, name, restype, *argtypes):
        function = getattr(self.lib, name)
        function.restype, function.argtypes = restype, argtypes
        return function

    def simple(self, name: str):
        """A call of a function that takes the instance alone."""
        function = self.f(name, c_int, c_void_p)
        return lambda: function(self.instance)

    def state_actions(self) -> list:
        """Get, set, free, serialize and deserialize FMU states (the same in FMI 2 and 3)."""
        c, rng, status, names = self.instance, self.rng, c_int, self.NAMES

        def get_state():
            state = c_void_p(rng.choice(self.states).value if self.states and rng.random() < 0.3
                             else None)
            if self.f(names["get"], status, c_void_p, POINTER(c_void_p))(
                    c, ctypes.byref(state)) == 0 and state.value not in [s.value for s in
                                                                          self.states]:
                self.states.append(state)

        def set_state():
            state = rng.choice(self.states) if self.states else c_void_p()
            self.f(names["set"], status, c_void_p, c_void_p)(c, state)

        def free_state():
            if self.states:
                state = self.states.pop(rng.randrange(len(self.states)))
                self.f(names["free"], status, c_void_p, POINTER(c_void_p))(
                    c, ctypes.byref(state))

        def serialize():
            if not self.states:
                return
            size, state = c_size_t(), rng.choice(self.states)
            if self.f(names["size"], status, c_void_p, c_void_p, POINTER(c_size_t))(
                    c, state, ctypes.byref(size)) != 0:
                return
            n = size.value + rng.choice((0, 0, 0, -1, 1))
            out = (ctypes.c_char * max(n, 1))()
            if self.f(names["serialize"], status, c_void_p, c_void_p, ctypes.c_char_p,
                      c_size_t)(c, state, out, max(n, 0)) == 0:
                self.blobs.append(bytes(out[:n]))

        def deserialize():
            data, state = self.blob(), c_void_p()
            if self.f(names["deserialize"], status, c_void_p, ctypes.c_char_p, c_size_t,
                      POINTER(c_void_p))(c, data, len(data), ctypes.byref(state)) == 0:
                self.states.append(state)

        def logging():
            categories = (c_char_p * 2)(rng.choice((b"logEvents", b"nonsense", None)),
                                        b"logStatusError")
            self.f(names["logging"], status, c_void_p, c_int, c_size_t, POINTER(c_char_p))(
                c, rng.choice((0, 1)), rng.randint(0, 2), categories)

        return [get_state, set_state, free_state, serialize, deserialize, logging]

    def run(self, calls: int) -> None:
        self.instantiate()
        if not self.instance:
            return
        actions = self.actions()
        for _ in range(calls):
            self.rng.choice(actions)()
        self.free()


class Fmi2(Fuzzer):
    NAMES = {"get": "fmi2GetFMUstate", "set": "fmi2SetFMUstate", "free": "fmi2FreeFMUstate",
             "size": "fmi2SerializedFMUstateSize", "serialize": "fmi2SerializeFMUstate",
             "deserialize": "fmi2DeSerializeFMUstate", "logging": "fmi2SetDebugLogging"}

    def __init__(self, library, resources, rng, target):
        super().__init__(library, resources, rng, target)
        self.valid = target.fmi2
        self._logger = fmi2CallbackLoggerTYPE(lambda *args: None)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = self._logger
        self._callbacks.allocateMemory = defaultCallbacks.allocateMemory
        self._callbacks.freeMemory = defaultCallbacks.freeMemory
        self.time = 0.0

    def instantiate(self):
        instantiate = self.f("fmi2Instantiate", c_void_p, c_char_p, c_int, c_char_p, c_char_p,
                             POINTER(fmi2CallbackFunctions), c_int, c_int)
        self.instance = instantiate(b"fuzz", 1, self.target.token.encode(),
                                    ("file://" + self.resources).encode(),
                                    ctypes.byref(self._callbacks), 0, self.rng.choice((0, 1)))

    def free(self):
        self.f("fmi2FreeInstance", None, c_void_p)(self.instance)

    def _array(self, kind, n):
        return (kind * max(n, 1))()

    def actions(self):
        c, rng, status, simple = self.instance, self.rng, c_int, self.simple

        def setup():
            self.f("fmi2SetupExperiment", status, c_void_p, c_int, c_double, c_double, c_int,
                   c_double)(c, rng.choice((0, 1)), rng.choice(REALS), rng.choice(REALS),
                             rng.choice((0, 1)), rng.choice(REALS))

        def access(name, kind, ctype, pool):
            def call():
                n = rng.randint(0, 4)
                vr = (c_uint32 * max(n, 1))(*self.vrs(kind, n))
                values = self._array(ctype, n)
                if name.startswith("fmi2Set"):
                    for k, v in enumerate(_values(rng, pool, n)):
                        values[k] = v
                null = rng.random() < 0.05
                self.f(name, status, c_void_p, POINTER(c_uint32), c_size_t, c_void_p)(
                    c, None if null else vr, n, None if null and n else values)
            return call

        def set_string():
            n = rng.randint(0, 2)
            vr = (c_uint32 * max(n, 1))(*self.vrs("String", n))
            values = (c_char_p * max(n, 1))(*[rng.choice(STRINGS) for _ in range(n)])
            self.f("fmi2SetString", status, c_void_p, POINTER(c_uint32), c_size_t,
                   POINTER(c_char_p))(c, vr, n, values)

        def get_string():
            n = rng.randint(0, 2)
            vr = (c_uint32 * max(n, 1))(*self.vrs("String", n))
            values = (c_char_p * max(n, 1))()
            self.f("fmi2GetString", status, c_void_p, POINTER(c_uint32), c_size_t,
                   POINTER(c_char_p))(c, vr, n, values)
            for v in values[:n]:
                if v is not None:
                    len(v)  # the string is readable

        def do_step():
            h = rng.choice((1e-3, 1e-3, 0.0, -1.0, float("nan"), 1e308, 0.5))
            t = self.time if rng.random() < 0.8 else rng.choice(REALS)
            if self.f("fmi2DoStep", status, c_void_p, c_double, c_double, c_int)(
                    c, t, h, 1) == 0:
                self.time = t + h

        def derivative():
            nu, nk = rng.randint(0, 3), rng.randint(0, 3)
            unknown = (c_uint32 * max(nu, 1))(*self.vrs("Float64", nu))
            known = (c_uint32 * max(nk, 1))(*self.vrs("Float64", nk))
            seed = (c_double * max(nk, 1))(*_values(rng, REALS, nk))
            out = (c_double * max(nu, 1))()
            self.f("fmi2GetDirectionalDerivative", status, c_void_p, POINTER(c_uint32),
                   c_size_t, POINTER(c_uint32), c_size_t, POINTER(c_double),
                   POINTER(c_double))(c, unknown, nu, known, nk, seed, out)

        return [setup, simple("fmi2EnterInitializationMode"),
                simple("fmi2ExitInitializationMode"), simple("fmi2Terminate"),
                simple("fmi2Reset"), *[access(f"fmi2{op}{name}", kind, ctype, pool)
                                       for op in ("Get", "Set") for name, kind, ctype, pool in
                                       (("Real", "Float64", c_double, REALS),
                                        ("Integer", "Int32", c_int, INTS),
                                        ("Boolean", "Boolean", c_int, INTS))],
                *[access("fmi2GetReal", "Float64", c_double, REALS)] * 3,
                set_string, get_string, do_step, do_step, derivative, *self.state_actions()]


class Fmi3(Fuzzer):
    NAMES = {"get": "fmi3GetFMUState", "set": "fmi3SetFMUState", "free": "fmi3FreeFMUState",
             "size": "fmi3SerializedFMUStateSize", "serialize": "fmi3SerializeFMUState",
             "deserialize": "fmi3DeserializeFMUState", "logging": "fmi3SetDebugLogging"}

    def __init__(self, library, resources, rng, target):
        super().__init__(library, resources, rng, target)
        self.valid, self.count = target.fmi3, target.count
        self._log = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)(lambda *args: None)
        self.time = 0.0

    def instantiate(self):
        instantiate = self.f("fmi3InstantiateCoSimulation", c_void_p, c_char_p, c_char_p,
                             c_char_p, c_bool, c_bool, c_bool, c_bool, POINTER(c_uint32),
                             c_size_t, c_void_p, c_void_p, c_void_p)
        self.instance = instantiate(b"fuzz", self.target.token.encode(), self.resources.encode(),
                                    False, self.rng.choice((False, True)), False, False, None, 0,
                                    None, ctypes.cast(self._log, c_void_p), None)

    def free(self):
        self.f("fmi3FreeInstance", None, c_void_p)(self.instance)

    def actions(self):
        c, rng, status, simple = self.instance, self.rng, c_int, self.simple

        def enter():
            self.f("fmi3EnterInitializationMode", status, c_void_p, c_bool, c_double, c_double,
                   c_bool, c_double)(c, rng.choice((False, True)), rng.choice(REALS),
                                     rng.choice(REALS), rng.choice((False, True)),
                                     rng.choice(REALS))

        def access(name, kind, ctype, pool):
            def call():
                n = rng.randint(0, 3)
                refs = self.vrs(kind, n)
                total = sum(self.count.get(r, 1) for r in refs) + rng.choice((0, 0, 0, -1, 1))
                total = max(total, 0)
                vr = (c_uint32 * max(n, 1))(*refs)
                values = (ctype * max(total, 1))()
                if "Set" in name:
                    for k, v in enumerate(_values(rng, pool, total)):
                        values[k] = v if ctype is not c_bool else bool(v)
                null = rng.random() < 0.05
                self.f(name, status, c_void_p, POINTER(c_uint32), c_size_t, c_void_p,
                       c_size_t)(c, None if null else vr, n, None if null and total else values,
                                 total)
            return call

        def set_string():
            n = rng.randint(0, 2)
            vr = (c_uint32 * max(n, 1))(*self.vrs("String", n))
            values = (c_char_p * max(n, 1))(*[rng.choice(STRINGS) for _ in range(n)])
            self.f("fmi3SetString", status, c_void_p, POINTER(c_uint32), c_size_t,
                   POINTER(c_char_p), c_size_t)(c, vr, n, values, n)

        def get_string():
            n = rng.randint(0, 2)
            vr = (c_uint32 * max(n, 1))(*self.vrs("String", n))
            values = (c_char_p * max(n, 1))()
            if self.f("fmi3GetString", status, c_void_p, POINTER(c_uint32), c_size_t,
                      POINTER(c_char_p), c_size_t)(c, vr, n, values, n) == 0:
                for v in values[:n]:
                    if v is not None:
                        len(v)

        def do_step():
            h = rng.choice((1e-3, 1e-3, 0.0, -1.0, float("nan"), 1e308, 0.5))
            t = self.time if rng.random() < 0.8 else rng.choice(REALS)
            flags = [c_bool() for _ in range(3)]
            last = c_double()
            if self.f("fmi3DoStep", status, c_void_p, c_double, c_double, c_bool,
                      POINTER(c_bool), POINTER(c_bool), POINTER(c_bool), POINTER(c_double))(
                    c, t, h, True, *[ctypes.byref(x) for x in flags], ctypes.byref(last)) == 0:
                self.time = t + h

        def derivative():
            nu, nk = rng.randint(0, 2), rng.randint(0, 2)
            unknowns, knowns = self.vrs("Float64", nu), self.vrs("Float64", nk)
            n_seed = sum(self.count.get(r, 1) for r in knowns) + rng.choice((0, 0, 1))
            n_out = sum(self.count.get(r, 1) for r in unknowns) + rng.choice((0, 0, -1))
            n_out = max(n_out, 0)
            seed = (c_double * max(n_seed, 1))(*_values(rng, REALS, n_seed))
            out = (c_double * max(n_out, 1))()
            self.f("fmi3GetDirectionalDerivative", status, c_void_p, POINTER(c_uint32),
                   c_size_t, POINTER(c_uint32), c_size_t, POINTER(c_double), c_size_t,
                   POINTER(c_double), c_size_t)(
                c, (c_uint32 * max(nu, 1))(*unknowns), nu, (c_uint32 * max(nk, 1))(*knowns),
                nk, seed, n_seed, out, n_out)

        return [enter, simple("fmi3ExitInitializationMode"), simple("fmi3Terminate"),
                simple("fmi3Reset"), simple("fmi3EnterStepMode"),
                *[access(f"fmi3{op}{name}", name, ctype, pool) for op in ("Get", "Set")
                  for name, ctype, pool in (("Float64", c_double, REALS),
                                            ("Int32", c_int32, INTS),
                                            ("Boolean", c_bool, INTS))],
                *[access("fmi3GetFloat64", "Float64", c_double, REALS)] * 3,
                set_string, get_string, do_step, do_step, derivative, *self.state_actions()]


def fuzz_schedule(path: Path) -> Path:
    """The schedule the fuzzed FMU carries: conditioned on a mouth, so that the mouth inputs
    move its reference (non-zero mouth gains)."""
    from vic.demos.give_water import demonstrations
    from vic.learning.fit import FitOptions, fit_schedule
    from vic.learning.schedule import save

    return save(fit_schedule(demonstrations(5, seed=1), FitOptions(mouth=(0.56, 0.01, 0.5))),
                path)


def contract_sizes(kind: str) -> int:
    return sum(v.count for v in contract.variables() if v.type == kind)


def known_crash(library, resources, fmi: int) -> None:
    """The sequence that once crashed: enter initialization, get a real, set mode = -1, get a
    real again."""
    fuzzer = (Fmi3 if fmi == 3 else Fmi2)(library, resources, random.Random(0),
                                          Target("controller"))
    fuzzer.instantiate()
    c, f = fuzzer.instance, fuzzer.f
    mode = contract.offsets()["mode"] if fmi == 2 else contract.fmi3_value_reference(0)
    tau = (contract.offsets()["tau"] if fmi == 2
           else contract.fmi3_value_reference([v.name for v in contract.variables()].index("tau")))
    if fmi == 2:
        f("fmi2SetupExperiment", c_int, c_void_p, c_int, c_double, c_double, c_int, c_double)(
            c, 0, 0.0, 0.0, 0, 0.0)
        f("fmi2EnterInitializationMode", c_int, c_void_p)(c)
        get = f("fmi2GetReal", c_int, c_void_p, POINTER(c_uint32), c_size_t, POINTER(c_double))
        out = (c_double * 1)()
        get(c, (c_uint32 * 1)(tau), 1, out)
        assert f("fmi2SetInteger", c_int, c_void_p, POINTER(c_uint32), c_size_t, POINTER(c_int))(
            c, (c_uint32 * 1)(mode), 1, (c_int * 1)(-1)) != 0
        get(c, (c_uint32 * 1)(tau), 1, out)
    else:
        f("fmi3EnterInitializationMode", c_int, c_void_p, c_bool, c_double, c_double, c_bool,
          c_double)(c, False, 0.0, 0.0, False, 0.0)
        get = f("fmi3GetFloat64", c_int, c_void_p, POINTER(c_uint32), c_size_t, POINTER(c_double),
                c_size_t)
        out = (c_double * contract.N_JOINTS)()
        get(c, (c_uint32 * 1)(tau), 1, out, contract.N_JOINTS)
        assert f("fmi3SetInt32", c_int, c_void_p, POINTER(c_uint32), c_size_t, POINTER(c_int32),
                 c_size_t)(c, (c_uint32 * 1)(mode), 1, (c_int32 * 1)(-1), 1) != 0
        get(c, (c_uint32 * 1)(tau), 1, out, contract.N_JOINTS)
    fuzzer.free()


def _child(job) -> None:
    """Run one job in a forked child; its exit status tells how it ended."""
    pid = os.fork()
    if pid == 0:
        status = 1
        try:
            signal.alarm(HANG_SECONDS)  # a hang ends as SIGALRM
            job()
            status = 0
        finally:
            os._exit(status)
    _, status = os.waitpid(pid, 0)
    return status


def run(binary: Path, resources: str, fmi: int, sequences: int, seed: int,
        calls: int = 40, fmu: str = "controller") -> list[str]:
    """Run `sequences` seeded sequences (and, on the controller, the known crash) in children;
    the problems."""
    library = ctypes.CDLL(str(binary))
    problems, target = [], Target(fmu)
    jobs = [("known crash", lambda: known_crash(library, resources, fmi))] \
        if fmu == "controller" else []
    for k in range(sequences):
        rng = random.Random(seed * 1_000_003 + k)
        cls = Fmi3 if fmi == 3 else Fmi2
        jobs.append((f"sequence {k} (seed {seed})",
                     lambda rng=rng: cls(library, resources, rng, target).run(calls)))
    for name, job in jobs:
        status = _child(job)
        if os.WIFSIGNALED(status):
            problems.append(f"{name}: killed by {signal.Signals(os.WTERMSIG(status)).name}")
        elif os.WEXITSTATUS(status) != 0:
            problems.append(f"{name}: exit status {os.WEXITSTATUS(status)}")
    return problems


def unpack(fmu: Path, folder: Path, fmi: int, identifier: str = "vic_controller") -> tuple[Path, str]:
    """The FMU's binary and resources folder, unzipped into `folder`."""
    import fmpy

    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    platform = fmpy.platform_tuple if fmi == 3 else fmpy.platform
    binary = folder / "binaries" / platform / f"{identifier}{fmpy.sharedLibraryExtension}"
    return binary, str(folder / "resources") + os.sep


def _sanitized(fmi: int, folder: Path, fmu: str) -> Path:
    """The FMU's binary built with AddressSanitizer and UBSan."""
    from vic import resources
    from vic.controller import export

    if fmu == "controller":
        src, spec = resources.fmu_sources(), export.CONTROLLER
    else:
        from vic.plant.export import PLANT, plant_sources

        src, spec = plant_sources(), PLANT
    flags = ["-g", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
             "-fno-sanitize-recover=undefined"]
    objects = []
    for name in spec.sources(fmi):
        base = export.GENERATED_CFLAGS if name in spec.generated else export.CFLAGS
        obj = folder / (Path(name).stem + ".o")
        subprocess.run(["cc", *base, *flags, f"-I{src}", f"-I{export.FMI_HEADERS}", "-c",
                        str(src / name), "-o", str(obj)], check=True)
        objects.append(str(obj))
    out = folder / f"{spec.identifier}_sanitized.so"
    subprocess.run(["cc", "-shared", *flags, "-o", str(out), *objects, "-lm"], check=True)
    return out


def unpack_fmu(fmu: str, schedule: Path, folder: Path, fmi: int) -> tuple[Path, str]:
    """Export the controller FMU (with `schedule`) or the plant FMU into `folder`; its binary
    and resources folder."""
    if fmu == "controller":
        from vic.controller.export import export

        return unpack(export(schedule, folder / f"c{fmi}.fmu", fmi), folder / f"u{fmi}", fmi)
    from vic.plant.export import MODEL_IDENTIFIER, export_plant

    return unpack(export_plant(folder / f"p{fmi}.fmu", fmi), folder / f"v{fmi}", fmi,
                  MODEL_IDENTIFIER)


def main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmi", type=int, choices=(2, 3), action="append")
    parser.add_argument("--fmu", choices=("controller", "plant"), default="controller")
    parser.add_argument("--sequences", type=int, default=300)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--sanitize", action="store_true")
    parser.add_argument("--binary")  # with --resources: run on this binary (no build)
    parser.add_argument("--resources")
    args = parser.parse_args(argv)
    versions = args.fmi or [2, 3]
    if args.binary:
        problems = run(Path(args.binary), args.resources, versions[0], args.sequences,
                       args.seed, fmu=args.fmu)
        print("\n".join(problems) or f"FMI {versions[0]}: {args.sequences} sequences, no problem")
        return 1 if problems else 0
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        schedule = fuzz_schedule(tmp / "s.vics")
        for fmi in versions:
            binary, res = unpack_fmu(args.fmu, schedule, tmp, fmi)
            env = dict(os.environ)
            if args.sanitize:
                binary = _sanitized(fmi, tmp, args.fmu)
                runtime = subprocess.run(["cc", "-print-file-name=libasan.so"], check=True,
                                         capture_output=True, text=True).stdout.strip()
                env.update(LD_PRELOAD=runtime, ASAN_OPTIONS="detect_leaks=0:abort_on_error=1",
                           UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
            result = subprocess.run([sys.executable, __file__, "--binary", str(binary),
                                     "--resources", res, "--fmi", str(fmi), "--fmu", args.fmu,
                                     "--sequences",
                                     str(args.sequences), "--seed", str(args.seed)], env=env)
            failed |= result.returncode
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
