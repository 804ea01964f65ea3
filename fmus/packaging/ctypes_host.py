"""A standard-library FMI 2.0 co-simulation host (ctypes): drive extracted FMUs from any CPython 3.

It imports nothing outside the standard library, so that it runs as a script in a CPython that has
no fmpy and no qauv (docs/standalone.md §4): `fmus/packaging/build.py` runs it with `trace` in a child of the
building CPython to find the standard-library modules a standalone FMU must carry, and the tests run
it with `loop` in other CPythons to show a standalone FMU's results unchanged there.

    python ctypes_host.py trace UNZIPDIR OUT       one run through every call the FMU's code serves;
                                                   OUT: "module<TAB>file" of every module imported
    python ctypes_host.py loop SPEC.json           a fixed-step loop of one or more FMUs in this process;
                                                   stdout: one line per communication point, %r floats

SPEC.json: {"fmus": [UNZIPDIR, ...], "parameters": [[fmu, vr, value], ...], "inputs": [[fmu, vr, value], ...],
"connections": [[from_fmu, from_vr, to_fmu, to_vr], ...], "outputs": [[fmu, vr], ...], "start": s, "step": s,
"steps": n}; inputs are set before every step, connections (outputs of the last communication point) too;
every FMU steps in the order given. Exit status 1 with the failing call on stderr when a call fails.
"""
import sys

#: The modules of the interpreter before this host imported anything of its own (`trace`).
_STARTUP = set(sys.modules)

import ctypes  # noqa: E402
import json  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402
from pathlib import Path  # noqa: E402

# Annotations other than plain names are strings, never evaluated, and what they name is imported for type checkers
# only: the host imports nothing more, and runs in CPythons older than 3.9 too.
TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

FMI2_OK, FMI2_ERROR = 0, 3
COSIMULATION = 1

_LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                           ctypes.c_char_p)


class _Callbacks(ctypes.Structure):
    _fields_ = [("logger", _LOGGER), ("allocateMemory", ctypes.c_void_p), ("freeMemory", ctypes.c_void_p),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


class CallError(RuntimeError):
    """An FMI call returned a status other than fmi2OK (or fmi2Instantiate returned NULL)."""


def model_description(unzipdir: str) -> "tuple[str, str, dict[str, tuple[int, str, str, str | None]]]":
    """(GUID, model identifier, {name: (value reference, type, causality, start)}) of an extracted FMU.

    Parameters
    ----------
    unzipdir : str
        The extracted FMU's folder.
    """
    path = f"{unzipdir}/modelDescription.xml"
    root = ET.parse(path).getroot()
    listed, cosimulation = root.find("ModelVariables"), root.find("CoSimulation")
    if listed is None or cosimulation is None or root.get("fmiVersion") != "2.0":
        raise ValueError(f"{path}: expected an FMI 2.0 co-simulation model description with ModelVariables")
    variables: dict[str, tuple[int, str, str, str | None]] = {}
    for v in listed:
        kind, name = v[0], v.get("name")
        assert name is not None, f"{path}: a variable without a name"
        variables[name] = (int(v.get("valueReference", "-1")), kind.tag, v.get("causality", "local"),
                           kind.get("start"))
    return root.get("guid", ""), cosimulation.get("modelIdentifier", ""), variables


class FMU:
    """One extracted FMI 2.0 co-simulation FMU's library, and its instances' calls.

    Every call raises CallError on a status other than fmi2OK; `log` collects (status, message).
    """

    def __init__(self, unzipdir: "str | Path") -> None:
        self.unzipdir = str(unzipdir)
        self.guid, self.identifier, self.variables = model_description(self.unzipdir)
        self.library = ctypes.CDLL(f"{self.unzipdir}/binaries/linux64/{self.identifier}.so")
        self.log: list[tuple[int, str]] = []
        self._logger = _LOGGER(self._log)
        libc = ctypes.CDLL(None)
        self._callbacks = _Callbacks(self._logger, ctypes.cast(libc.calloc, ctypes.c_void_p).value,
                                     ctypes.cast(libc.free, ctypes.c_void_p).value, None, None)
        self.library.fmi2Instantiate.restype = ctypes.c_void_p
        self._resources = Path(self.unzipdir, "resources").resolve().as_uri().encode()

    def _log(self, environment: "int | None", instance: "bytes | None", status: int, category: "bytes | None",
             message: "bytes | None", argument: "bytes | None") -> None:
        text = argument if message == b"%s" else message
        self.log.append((status, (text or b"").decode("utf-8", "replace")))

    def instantiate(self, name: str = "instance", logging_on: bool = True) -> int:
        """A new instance (its fmi2Component, an int); CallError when fmi2Instantiate returns NULL."""
        component = self.library.fmi2Instantiate(name.encode(), COSIMULATION, self.guid.encode(), self._resources,
                                                 ctypes.byref(self._callbacks), 0, int(logging_on))
        if not component:
            raise CallError(f"fmi2Instantiate of {self.identifier} returned NULL: {self.log[-1:]}")
        return component

    def call(self, function: str, component: int, *arguments: object) -> None:
        """fmi2<function>(component, *arguments) (ctypes arguments); CallError unless it returns fmi2OK."""
        status = getattr(self.library, f"fmi2{function}")(ctypes.c_void_p(component), *arguments)
        if status != FMI2_OK:
            raise CallError(f"fmi2{function} of {self.identifier} returned {status}: {self.log[-1:]}")

    def initialize(self, component: int, start: float = 0.0) -> None:
        """fmi2SetupExperiment (no tolerance, no stop time), fmi2Enter- and fmi2ExitInitializationMode."""
        self.call("SetupExperiment", component, 0, ctypes.c_double(0.0), ctypes.c_double(start), 0,
                  ctypes.c_double(0.0))
        self.call("EnterInitializationMode", component)
        self.call("ExitInitializationMode", component)

    def set_reals(self, component: int, vrs: "Sequence[int]", values: "Sequence[float]") -> None:
        n = len(vrs)
        self.call("SetReal", component, (ctypes.c_uint * n)(*vrs), ctypes.c_size_t(n), (ctypes.c_double * n)(*values))

    def get_reals(self, component: int, vrs: "Sequence[int]") -> "list[float]":
        n = len(vrs)
        values = (ctypes.c_double * n)()
        self.call("GetReal", component, (ctypes.c_uint * n)(*vrs), ctypes.c_size_t(n), values)
        return list(values)

    def step(self, component: int, t: float, h: float) -> None:
        self.call("DoStep", component, ctypes.c_double(t), ctypes.c_double(h), 1)

    def free(self, component: int) -> None:
        self.library.fmi2FreeInstance(ctypes.c_void_p(component))


def _vrs(fmu: FMU, kind: str, causalities: "tuple[str, ...]" = ("input", "output", "parameter", "local",
                                                                "calculatedParameter")) -> "list[int]":
    return [vr for vr, tag, causality, _ in fmu.variables.values() if tag == kind and causality in causalities]


def _state_round_trip(fmu: FMU, component: int) -> None:
    """fmi2GetFMUstate, serialize, deserialize, fmi2SetFMUstate and free both states."""
    state, restored, size = ctypes.c_void_p(), ctypes.c_void_p(), ctypes.c_size_t()
    fmu.call("GetFMUstate", component, ctypes.byref(state))
    fmu.call("SerializedFMUstateSize", component, state, ctypes.byref(size))
    data = (ctypes.c_char * size.value)()
    fmu.call("SerializeFMUstate", component, state, data, size)
    fmu.call("DeSerializeFMUstate", component, data, size, ctypes.byref(restored))
    fmu.call("SetFMUstate", component, restored)
    fmu.call("FreeFMUstate", component, ctypes.byref(state))
    fmu.call("FreeFMUstate", component, ctypes.byref(restored))


def _refused(fmu: FMU, function: str, *arguments: "Any") -> None:
    """Run a call that the FMU is expected to refuse; its status is not checked."""
    try:
        fmu.call(function, *arguments)
    except CallError:
        pass


def exercise(fmu: FMU) -> None:
    """One run through the calls the FMU's Python code serves, including its refusals.

    Two instances: one initialized with its defaults, stepped, its values read of every type, its state
    taken, serialized, restored and freed, a NaN input refused, terminated and reset; one whose first Real
    parameter is NaN, refused at fmi2ExitInitializationMode.
    """
    reals, inputs = _vrs(fmu, "Real"), _vrs(fmu, "Real", ("input",))
    parameters = _vrs(fmu, "Real", ("parameter",))
    component = fmu.instantiate("trace")
    fmu.call("SetDebugLogging", component, 1, ctypes.c_size_t(0), None)
    fmu.initialize(component)
    for k in range(20):
        fmu.step(component, 0.01 * k, 0.01)
    fmu.get_reals(component, reals)
    for kind, ctype in (("Integer", ctypes.c_int), ("Boolean", ctypes.c_int), ("String", ctypes.c_char_p)):
        vrs = _vrs(fmu, kind)
        if vrs:
            fmu.call(f"Get{kind}", component, (ctypes.c_uint * len(vrs))(*vrs), ctypes.c_size_t(len(vrs)),
                     (ctype * len(vrs))())
    _state_round_trip(fmu, component)
    if inputs:
        fmu.set_reals(component, inputs[:1], [float("nan")])
        _refused(fmu, "DoStep", component, ctypes.c_double(0.2), ctypes.c_double(0.01), 1)
    _refused(fmu, "SetReal", component, (ctypes.c_uint * 1)(10**6), ctypes.c_size_t(1), (ctypes.c_double * 1)(0.0))
    fmu.call("Terminate", component)
    fmu.call("Reset", component)
    fmu.free(component)
    component = fmu.instantiate("refused")
    if parameters:
        fmu.set_reals(component, parameters[:1], [float("nan")])
    _refused(fmu, "SetupExperiment", component, 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0,
             ctypes.c_double(0.0))
    _refused(fmu, "EnterInitializationMode", component)
    _refused(fmu, "ExitInitializationMode", component)
    fmu.free(component)


def trace(unzipdir: str, out: str) -> None:
    """Write "module<TAB>file" of every module imported in this process once `exercise` has run the FMU.

    The host's own modules (ctypes, xml.etree, ...) are dropped from sys.modules before the FMU is loaded,
    so that a module the FMU's code imports is imported again, and listed, even when the host had it.
    """
    fmu = FMU(unzipdir)
    host = set(sys.modules) - _STARTUP
    for name in host:
        del sys.modules[name]
    exercise(fmu)
    lines = [f"{name}\t{getattr(module, '__file__', None) or ''}" for name, module in sorted(sys.modules.items())]
    with open(out, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def loop(spec: "dict[str, Any]") -> "list[list[float]]":
    """Run the fixed-step loop of SPEC (see the module docstring); return the rows of the communication points."""
    fmus = [FMU(d) for d in spec["fmus"]]
    components = [f.instantiate(f"{f.identifier}{i}") for i, f in enumerate(fmus)]
    try:
        for i, vr, value in spec.get("parameters", []):
            fmus[i].set_reals(components[i], [vr], [value])
        for f, c in zip(fmus, components):
            f.initialize(c, spec["start"])
        rows = [_row(fmus, components, spec, spec["start"])]
        for k in range(spec["steps"]):
            t = spec["start"] + k * spec["step"]
            for i, vr, value in spec.get("inputs", []):
                fmus[i].set_reals(components[i], [vr], [value])
            for source, source_vr, target, target_vr in spec.get("connections", []):
                fmus[target].set_reals(components[target], [target_vr],
                                       fmus[source].get_reals(components[source], [source_vr]))
            for f, c in zip(fmus, components):
                f.step(c, t, spec["step"])
            rows.append(_row(fmus, components, spec, spec["start"] + (k + 1) * spec["step"]))
        for f, c in zip(fmus, components):
            f.call("Terminate", c)
        return rows
    finally:
        for f, c in zip(fmus, components):
            f.free(c)


def _row(fmus: "list[FMU]", components: "list[int]", spec: "dict[str, Any]", t: float) -> "list[float]":
    return [t] + [fmus[i].get_reals(components[i], [vr])[0] for i, vr in spec["outputs"]]


def main(argv: "list[str]") -> int:
    """The command line of the module docstring; returns the exit status."""
    if len(argv) == 3 and argv[0] == "trace":
        trace(argv[1], argv[2])
        return 0
    if len(argv) == 2 and argv[0] == "loop":
        with open(argv[1], encoding="utf-8") as f:
            spec = json.load(f)
        try:
            rows = loop(spec)
        except CallError as error:
            print(f"error: {error}", file=sys.stderr)
            return 1
        sys.stdout.write("".join(" ".join(repr(v) for v in row) + "\n" for row in rows))
        return 0
    print("usage: ctypes_host.py trace UNZIPDIR OUT | loop SPEC.json", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
