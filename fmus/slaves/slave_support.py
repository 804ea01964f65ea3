"""What the QAUV FMU slaves share: declared interface, the binding's value table, errors, FMU state.

Runs inside the FMUs, so it uses only the standard library and the copy of
pythonfmu that every FMU carries (its `Fmi2Slave` API; the FMU's own binding,
fmus/native/binding.c, calls the slave, not pythonfmu's wrapper). That copy is
a subpackage of the FMU's own package, `qauv_<hash>.pythonfmu`, imported as
such: whatever pythonfmu the host has on sys.path or in sys.modules, the
slave never sees it (`_pythonfmu`). The installed qauv, which carries no copy,
uses the installed pythonfmu.

Values. Every Real variable lives in one `array('d')`, `self.reals`: the
outputs first, then the inputs, then the parameters, each in declaration order. The
binding reads and writes it directly for fmi2GetReal/fmi2SetReal, so a slave
must keep the output slots current: `publish()` writes `output_values()` into
them after initialization, a restored FMU state, and whenever the binding finds
them stale before the first step; each step writes what `step()` returns. While
the slave steps, the binding's fmi2DoStep reads the inputs and writes the
outputs itself around `step()` (see `binding_step`). A Real variable is also
an attribute of the slave under its FMI name (a property on that slot).
Every Integer and Boolean variable lives in one `array('q')`, `self.integers`,
the outputs first, then the inputs, then the rest, each in declaration order
(as the Reals), a Boolean as 0 or 1: the binding reads and writes it
directly for fmi2Get/fmi2SetInteger and fmi2Get/fmi2SetBoolean, and the
variable is an attribute on its slot (an int, or a bool), always current.

Errors. A refused call logs the reason with status error and keeps the
state; the binding returns fmi2Error for it (doStep also returns False).
Nothing raises into the binding: an exception is logged as an internal error.

Call states. The binding checks every FMI call against the FMI 2.0
co-simulation state machine (docs/binding.md); `binding_table` gives it, per
variable, the states in which fmi2Set may write it (`settable_states`), so
that every slave built on this class is checked the same way.
"""
from __future__ import annotations

import importlib
import importlib.util
import math
import struct
from array import array
from collections import namedtuple
from dataclasses import fields
from functools import partial

from .compiled import compilation_note

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping, Sequence
    from dataclasses import Field
    from types import ModuleType
    from typing import Any

    import pythonfmu
    from _typeshed import DataclassInstance


def _pythonfmu() -> ModuleType:
    """The pythonfmu of this code: the FMU's own copy, <its package>.pythonfmu, where it carries one, else the
    installed one (the installed qauv, and the build)."""
    own = f"{__name__.split('.')[0]}.pythonfmu"
    return importlib.import_module(own if importlib.util.find_spec(own) is not None else "pythonfmu")


_fmi2 = _pythonfmu()
Boolean, DefaultExperiment, Integer, Real = _fmi2.Boolean, _fmi2.DefaultExperiment, _fmi2.Integer, _fmi2.Real
String = _fmi2.String
Fmi2Causality, Fmi2Slave, Fmi2Variability = _fmi2.Fmi2Causality, _fmi2.Fmi2Slave, _fmi2.Fmi2Variability
Fmi2Initial, Fmi2Status = _fmi2.enums.Fmi2Initial, _fmi2.enums.Fmi2Status

#: One interface variable: Python type (float, int, bool, str), causality
#: ('parameter', 'input', 'output', or 'local' for the derivatives of the continuous states), unit ('' for
#: none), description, start.
Var = namedtuple("Var", "name type causality unit description start")

_KINDS = {float: Real, int: Integer, bool: Boolean, str: String}
_KIND_NAMES = {kind.__name__: kind for kind in _KINDS.values()}
#: What a refused fmi2Get<kind> returns: one value per value reference.
_FILLER = {Real: math.nan, Integer: 0, Boolean: False, String: ""}
_VARIABILITY = {"parameter": Fmi2Variability.fixed, "input": Fmi2Variability.continuous,
                "output": Fmi2Variability.continuous, "local": Fmi2Variability.continuous}
#: The unit of a time derivative of a quantity in each unit the continuous states have.
_RATE_UNITS = {"m": "m/s", "rad": "rad/s", "m/s": "m/s2", "rad/s": "rad/s2", "N": "N/s"}

#: The FMI 2.0 co-simulation and Model Exchange states of the binding (fmus/native/binding.c), one bit each.
STATES = {"instantiated": 1, "initializationMode": 2, "stepComplete": 4, "stepFailed": 8, "terminated": 16,
          "error": 32, "stepInProgress": 64, "eventMode": 128, "continuousTimeMode": 256}
#: The binding's code of each kind of variable.
_KIND_CODES = {Real: "R", Integer: "I", Boolean: "B", String: "S"}


def settable_states(causality: pythonfmu.Fmi2Causality, variability: pythonfmu.Fmi2Variability,
                    initial: pythonfmu.Fmi2Initial | None = None) -> int:
    """The states in which fmi2Set may write a variable (FMI 2.0.4 §4.2.4 and §3.2.3, the notes to fmi2SetXXX), as a mask.

    Parameters
    ----------
    causality : pythonfmu.Fmi2Causality
    variability : pythonfmu.Fmi2Variability
    initial : pythonfmu.Fmi2Initial, optional
        None: the standard's default for the causality and variability (exact for a parameter,
        calculated for an output, a local or a calculated parameter).

    Returns
    -------
    int
        The sum of the STATES bits: instantiated for initial exact or approx, initializationMode for
        initial exact, stepComplete and (Model Exchange) eventMode for a tunable parameter; an input in
        all these and continuousTimeMode; a constant, an independent variable or a calculated
        parameter in none.
    """
    if variability == Fmi2Variability.constant or causality == Fmi2Causality.calculatedParameter:
        return 0
    if causality == Fmi2Causality.input:
        return (STATES["instantiated"] | STATES["initializationMode"] | STATES["stepComplete"] | STATES["eventMode"]
                | STATES["continuousTimeMode"])
    if initial is None:
        initial = Fmi2Initial.exact if causality == Fmi2Causality.parameter else Fmi2Initial.calculated
    states = STATES["instantiated"] if initial in (Fmi2Initial.exact, Fmi2Initial.approx) else 0
    states |= STATES["initializationMode"] if initial == Fmi2Initial.exact else 0
    tunable = causality == Fmi2Causality.parameter and variability == Fmi2Variability.tunable
    return states | (STATES["stepComplete"] | STATES["eventMode"] if tunable else 0)


#: Whether this process has been told how the model code runs (compiled or from source), see `_note_compilation`.
_COMPILATION_NOTED = []

#: The paper's scenario: 600 s at a 0.01 s communication step.
PAPER_EXPERIMENT = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.01)


def _variability(var: Var) -> pythonfmu.Fmi2Variability:
    """A Var's FMI variability: an Integer or Boolean input or output is discrete (FMI 2.0 allows no continuous
    one)."""
    if var.causality in ("input", "output") and var.type is not float:
        return Fmi2Variability.discrete
    return _VARIABILITY[var.causality]


def real(name: str, causality: str, unit: str, description: str, start: float = 0.0) -> Var:
    return Var(name, float, causality, unit, description, float(start))


def parameter_vars(defaults: DataclassInstance, doc: Mapping[str, tuple[str, str]]) -> tuple[Var, ...]:
    """Var declarations of the fields of a parameter dataclass instance, its values as start values.

    doc: {field name: (unit, description)}. A field's type is its annotation, a type or, where the dataclass's
    module is compiled (Cython keeps annotations as text), the name of a builtin type.
    """
    def declared(f: Field[Any]) -> Var:
        kind = f.type if isinstance(f.type, type) else {t.__name__: t for t in (float, int, bool, str)}[f.type]
        value = getattr(defaults, f.name)
        return real(f.name, "parameter", *doc[f.name], value) if kind is float else \
            Var(f.name, kind, "parameter", *doc[f.name], value)
    return tuple(declared(f) for f in fields(defaults))


def derivative_name(state: str) -> str:
    """The name of the variable that holds the time derivative of continuous state `state`: der(<state>)."""
    return f"der({state})"


def derivative_vars(states: Iterable[Var]) -> tuple[Var, ...]:
    """The local Real variables der(<state>) of the continuous states `states` (Var declarations), in order."""
    return tuple(real(derivative_name(v.name), "local", _RATE_UNITS[v.unit], f"time derivative of {v.name}")
                 for v in states)


def _slot_property(slot: int) -> property:
    """The attribute of a Real variable: its slot in `reals`."""
    return property(lambda self: self.reals[slot], lambda self, value: self.reals.__setitem__(slot, value))


def _integer_property(slot: int, kind: type) -> property:
    """The attribute of an Integer (kind int) or Boolean (kind bool) variable: its slot in `integers`."""
    if kind is bool:
        return property(lambda self: self.integers[slot] != 0,
                        lambda self, value: self.integers.__setitem__(slot, 1 if value else 0))
    return property(lambda self: self.integers[slot], lambda self, value: self.integers.__setitem__(slot, value))


class IntegerBlock:
    """Consecutive slots of a slave's `integers`: `write(values)` packs ints (a bool as 0 or 1), `read()` unpacks
    them, each one struct call."""

    def __init__(self, raw: memoryview, offset: int, n: int) -> None:
        self._raw, self._offset, self._struct = raw, offset, struct.Struct(f"={n}q")

    def write(self, values: Iterable[int]) -> None:
        self._struct.pack_into(self._raw, self._offset, *values)

    def read(self) -> tuple[int, ...]:
        return self._struct.unpack_from(self._raw, self._offset)


class QAUVSlave(Fmi2Slave):
    """A slave whose interface is the class attribute VARIABLES.

    Subclasses implement `output_values()` (the outputs in declaration order;
    until exitInitializationMode what the parameters imply), `start()` (build
    the model from the parameters), optionally `initialize()` (outputs from the
    inputs at exitInitializationMode), `step(t, h, *inputs)` (advance over
    [t, t + h] from the Real inputs, one tuple of floats per group of
    INPUT_GROUPS, and return the new outputs as `output_values()` would; may
    raise ValueError: the step is refused and the state kept) and
    `snapshot()`/`restore()` of their internal state.
    """

    VARIABLES: tuple[Var, ...] = ()
    #: Model Exchange: the number of continuous states, the first Real outputs in order (0: co-simulation only).
    CONTINUOUS_STATES = 0
    #: Whether the instance was made for Model Exchange (`model_exchange_table`).
    model_exchange = False
    #: The sizes of the groups of Real inputs (in declaration order), each an argument of `step()`; None: all in one.
    INPUT_GROUPS: tuple[int, ...] | None = None
    default_experiment = PAPER_EXPERIMENT

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        outputs = [v for v in cls.VARIABLES if v.type is float and v.causality == "output"]
        if cls.CONTINUOUS_STATES and not any(v.causality == "local" for v in cls.VARIABLES):
            cls.VARIABLES = cls.VARIABLES + derivative_vars(outputs[:cls.CONTINUOUS_STATES])
        reals = {c: [v for v in cls.VARIABLES if v.type is float and v.causality == c]
                 for c in ("output", "input", "parameter", "local")}
        cls._REAL_ORDER = tuple(reals["output"] + reals["input"] + reals["parameter"] + reals["local"])
        cls._DERIVATIVE_SLOT = len(cls._REAL_ORDER) - len(reals["local"])
        cls._N_OUTPUTS = len(reals["output"])
        cls._INPUTS = slice(cls._N_OUTPUTS, cls._N_OUTPUTS + len(reals["input"]))
        for slot, var in enumerate(cls._REAL_ORDER):
            setattr(cls, var.name, _slot_property(slot))
        integers = [v for v in cls.VARIABLES if v.type in (int, bool)]
        cls._INTEGER_ORDER = tuple(sorted(integers, key=lambda v: (v.causality != "output", v.causality != "input")))
        cls._N_INTEGER_OUTPUTS = sum(v.causality == "output" for v in integers)
        for slot, var in enumerate(cls._INTEGER_ORDER):
            setattr(cls, var.name, _integer_property(slot, var.type))

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.reals = array("d", [0.0 if v.causality in ("output", "local") else v.start for v in self._REAL_ORDER])
        self.integers = array("q", [int(v.start) for v in self._INTEGER_ORDER])
        # the outputs are written and the inputs read as packed doubles: one call each, no per-value Python
        self._raw = memoryview(self.reals).cast("B")
        self._pack_outputs = struct.Struct(f"={self._N_OUTPUTS}d").pack_into
        n_inputs = self._INPUTS.stop - self._INPUTS.start
        self._unpack_inputs = struct.Struct(f"={n_inputs}d").unpack_from
        self._inputs_offset = self._INPUTS.start * self.reals.itemsize
        groups = self.INPUT_GROUPS if self.INPUT_GROUPS is not None else (n_inputs,) if n_inputs else ()
        self._input_groups = tuple(groups)
        if sum(self._input_groups) != n_inputs or min(self._input_groups, default=0) < 0:
            raise TypeError(f"{type(self).__name__}.INPUT_GROUPS = {self.INPUT_GROUPS!r}: expected sizes >= 0 "
                            f"summing to its {n_inputs} Real inputs")
        slot = {v.name: i for i, v in enumerate(self._REAL_ORDER)}
        slot.update({v.name: i for i, v in enumerate(self._INTEGER_ORDER)})
        for var in self.VARIABLES:
            if var.type is str:
                setattr(self, var.name, var.start)
            getter = (partial(self.reals.__getitem__, slot[var.name]) if var.type is float
                      else partial(getattr, self, var.name))
            self.register_variable(_KINDS[var.type](
                var.name, causality=getattr(Fmi2Causality, var.causality),
                variability=_variability(var), description=var.description,
                start=None if var.causality in ("output", "local") else var.start, getter=getter))
        self._getters = {kind: {} for kind in _FILLER}
        self._setters = {kind: {} for kind in _FILLER}
        self._slots = {}
        for vr, var in self.vars.items():
            self._getters[type(var)][vr] = var.getter
            if var.causality not in (Fmi2Causality.output, Fmi2Causality.local):
                self._setters[type(var)][vr] = partial(setattr, self, var.name)
            if not isinstance(var, String):
                self._slots[vr] = slot[var.name]
        self.started = False
        self.publish()
        self._note_compilation()

    def _note_compilation(self) -> None:
        """Log once per process, as a warning, when the model code runs from source instead of compiled."""
        if not _COMPILATION_NOTED:
            _COMPILATION_NOTED.append(True)
            note = compilation_note(__name__.split(".")[0])
            if note:
                self.log(f"{self.instance_name}: {note}", Fmi2Status.warning)

    def output_values(self) -> Sequence[float]:
        """The outputs in declaration order (floats)."""
        raise NotImplementedError

    def publish(self) -> None:
        """Write `output_values()` into the output slots of `reals`."""
        try:
            self.publish_outputs(self.output_values())
        except Exception as error:  # noqa: BLE001 (nothing may raise into the binding)
            self.log(f"{self.instance_name}: outputs: {_reason(error)}", Fmi2Status.error)

    def inputs(self, time: float) -> list[tuple[float, ...]]:
        """The Real inputs as `step()` takes them: one tuple of floats per group of INPUT_GROUPS (a list).

        Raises ValueError naming the first input that is NaN or infinite, its value and `time` (s).
        """
        values = self._unpack_inputs(self._raw, self._inputs_offset)
        if not math.isfinite(sum(values)):  # NaN and inf propagate
            for var, value in zip(self._REAL_ORDER[self._INPUTS], values):
                if not math.isfinite(value):
                    raise ValueError(f"input {var.name} = {value!r} at t = {time!r} s: expected a finite number")
        groups, first = [], 0
        for size in self._input_groups:
            groups.append(values[first:first + size])
            first += size
        return groups

    def publish_outputs(self, outputs: Iterable[float]) -> None:
        """Write `outputs` (the Real outputs in declaration order, numbers) into their slots of `reals`."""
        self._pack_outputs(self._raw, 0, *outputs)

    def integer_block(self, names: Sequence[str]) -> IntegerBlock:
        """The Integer or Boolean variables `names`, consecutive in declaration order, read and written in one
        call each (IntegerBlock): a slave's flags and counts at every step without a Python call per value."""
        order = [v.name for v in self._INTEGER_ORDER]
        first = order.index(names[0]) if names and names[0] in order else -1
        if first < 0 or order[first:first + len(names)] != list(names):
            raise TypeError(f"{type(self).__name__}: {', '.join(names)}: expected Integer or Boolean variables "
                            "declared one after the other")
        return IntegerBlock(memoryview(self.integers).cast("B"), first * self.integers.itemsize, len(names))

    def binding_table(self) -> tuple[array[float], array[int], list[tuple[int, str, int, int, str]]]:
        """The FMU binding's table of the variables.

        Returns
        -------
        tuple
            (reals, integers, [(value reference, kind, slot, states, label)]): `reals` and `integers`,
            then per variable its kind ('R', 'I', 'B', 'S'), its slot in `reals` (a Real) or in `integers`
            (an Integer or Boolean; -1 for a String), the states in which fmi2Set may write it
            (`settable_states`) and "name (causality, variability)" for messages.
        """
        return self.reals, self.integers, [(vr, _KIND_CODES[type(var)], self._slots.get(vr, -1),
                             settable_states(var.causality, var.variability, var.initial),
                             f"{var.name} ({var.causality.name}, {var.variability.name})")
                            for vr, var in self.vars.items()]

    def parameters(self) -> dict[str, Any]:
        """{parameter name: value} as set by the importer."""
        return {v.name: getattr(self, v.name) for v in self.VARIABLES if v.causality == "parameter"}

    def initialize(self) -> None:
        """After start() at exitInitializationMode: compute outputs from the inputs then present (default: none)."""

    def exit_initialization_mode(self) -> None:
        try:
            for name, value in self.parameters().items():
                if isinstance(value, float) and not math.isfinite(value):
                    raise ValueError(f"parameter {name} = {value!r}: expected a finite number")
            self.start()
            self.initialize()
        except Exception as error:  # noqa: BLE001 (nothing may raise into the binding)
            self.log(f"{self.instance_name}: {_reason(error)}", Fmi2Status.error)
            return
        self.started = True
        self.publish()

    def do_step(self, current_time: float, step_size: float) -> bool:
        if not self.started:
            self.log("doStep called before exitInitializationMode", Fmi2Status.error)
            return False
        try:
            self.publish_outputs(self.step(current_time, step_size, *self.inputs(current_time)))
        except Exception as error:  # noqa: BLE001 (nothing may raise into the binding)
            self.step_refused(error)
            return False
        return True

    def step_refused(self, error: Exception) -> None:
        """Log why a step was refused: `error`, raised by it; the state is kept."""
        self.log(f"{self.instance_name}: {_reason(error)}; step refused, state kept", Fmi2Status.error)

    def binding_step(self) -> tuple[Callable[..., Sequence[float]], Callable[[Iterable[float]], None],
                                    Callable[[Exception], None], int, int, tuple[int, ...]]:
        """What fmi2DoStep calls instead of `do_step` while the slave steps and its inputs are finite.

        Returns
        -------
        tuple
            (step, publish_outputs, step_refused, number of Real outputs, number of Integer and Boolean
            outputs (the first slots of `integers`; the compiled step's), INPUT_GROUPS as sizes): the
            binding calls step(t, h, *inputs) with the inputs read from `reals` as `inputs()` gives them,
            writes the outputs step returns into `reals` itself when they are a tuple of floats, else
            through publish_outputs, and passes an exception of either to step_refused: `do_step`'s
            work, with its results.
        """
        return (self.step, self.publish_outputs, self.step_refused, self._N_OUTPUTS, self._N_INTEGER_OUTPUTS,
                self._input_groups)

    def step_entry(self) -> tuple[object, object] | None:
        """`step` in C where the model runs compiled, (capsule, model) as `compiled.c_entry` gives it: the binding
        calls it on its Real slots (the inputs as `binding_step` places them, the outputs into the first
        _N_OUTPUTS slots) and its Integer and Boolean slots (the outputs first, _N_INTEGER_OUTPUTS of them, then
        the inputs) while the slave steps and its Real inputs are finite, with no Python object between; it
        must do all that `step` does, raising what `step` raises. None (this default) for `step` only. Asked
        for again after each exitInitializationMode and restored FMU state."""
        return None

    def derivative_table(self) -> tuple[int, int, Callable[[float], Sequence[float] | None] | None]:
        """What the binding's Model Exchange functions and the der(<state>) variables use (docs/model-exchange.md).

        Returns
        -------
        tuple
            (number of continuous states, slot of the first der(<state>) in `reals`, the bound
            `binding_derivatives`): the states are the first Real outputs, in `reals`, read and
            written there by the binding; no event indicators. While the slave steps and its inputs
            are finite the binding calls the compiled right-hand side of `derivative_entry()` on its
            Real slots, else, and where that refuses, `binding_derivatives(time)`, which checks the
            states and inputs and logs why it refuses. (0, -1, None) for a slave without continuous
            states.
        """
        if not self.CONTINUOUS_STATES:
            return 0, -1, None
        return self.CONTINUOUS_STATES, self._DERIVATIVE_SLOT, self.binding_derivatives

    def derivative_function(self) -> Callable[..., Sequence[float]]:
        """Model Exchange: f(time, states, *inputs), d/dt of the continuous states (`states`: the first
        CONTINUOUS_STATES slots of `reals`) at `time` (s) under the inputs (as `step` takes them), raising
        ValueError for a state the model refuses: the started model's own function, which
        `binding_derivatives` calls."""
        raise NotImplementedError

    def derivative_entry(self) -> tuple[object, object] | None:
        """Model Exchange: `derivative_function()` in C where the model runs compiled, (capsule, model) as
        `compiled.c_entry` gives it, which the binding calls on its Real slots with no Python object between;
        None (this default) for the Python function only. Asked for again after each exitInitializationMode and
        restored FMU state."""
        return None

    def enter_model_exchange(self) -> None:
        """Make this a Model Exchange instance (fmi2Instantiate with fmi2ModelExchange).

        Raises
        ------
        TypeError
            The slave has no continuous states (CONTINUOUS_STATES = 0): co-simulation only.
        """
        if not self.CONTINUOUS_STATES:
            raise TypeError(f"{self.instance_name}: this FMU has no Model Exchange interface (co-simulation only)")
        self.model_exchange = True

    def binding_derivatives(self, time: float) -> Sequence[float] | None:
        """fmi2GetDerivatives at `time` (s): `derivative_function()(time, states, *inputs)`, a tuple of floats, or
        None after logging why not (a non-finite input, a state the model refuses, not initialized)."""
        try:
            if not self.started:
                raise ValueError("called before exitInitializationMode")
            states = tuple(self.reals[:self.CONTINUOUS_STATES])
            return self.derivative_function()(time, states, *self.inputs(time))
        except Exception as error:  # noqa: BLE001 (nothing may raise into the binding)
            self.log(f"{self.instance_name}: fmi2GetDerivatives at t = {time!r} s: {_reason(error)}",
                     Fmi2Status.error)
            return None

    # fmi2Get/fmi2Set of the kinds the binding does not handle itself (and of Reals for other
    # callers): one dictionary look-up and call per value reference; an unknown or mistyped
    # value reference is logged, not raised, so that the binding reports fmi2Error.
    def get_real(self, vrs: Sequence[int]) -> list[float]:
        return self._get(Real, vrs)

    def get_integer(self, vrs: Sequence[int]) -> list[int]:
        return self._get(Integer, vrs)

    def get_boolean(self, vrs: Sequence[int]) -> list[bool]:
        return self._get(Boolean, vrs)

    def get_string(self, vrs: Sequence[int]) -> list[str]:
        return self._get(String, vrs)

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        self._set(Real, vrs, values)

    def set_integer(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        self._set(Integer, vrs, values)

    def set_boolean(self, vrs: Sequence[int], values: Sequence[bool]) -> None:
        self._set(Boolean, vrs, values)

    def set_string(self, vrs: Sequence[int], values: Sequence[str]) -> None:
        self._set(String, vrs, values)

    def _get(self, kind: type, vrs: Sequence[int]) -> list[Any]:
        getters = self._getters[kind]
        try:
            return [getters[vr]() for vr in vrs]
        except KeyError as missing:
            self._refuse(kind, "get", missing.args[0])
            return [_FILLER[kind]] * len(vrs)

    def _set(self, kind: type, vrs: Sequence[int], values: Sequence[Any]) -> None:
        """Set all or, when one value reference is unknown or mistyped, none."""
        setters = self._setters[kind]
        refused = next((vr for vr in vrs if vr not in setters), None)
        if refused is not None:
            self._refuse(kind, "set", refused)
            return
        for vr, value in zip(vrs, values):
            setters[vr](value)

    def refuse_access(self, action: str, kind: str, vr: int) -> None:
        """Log why value reference `vr` cannot be read or written ('get'/'set') as kind 'Real', 'Integer', ..."""
        self._refuse(_KIND_NAMES[kind], action, vr)

    def _refuse(self, kind: type, action: str, vr: int) -> None:
        var = self.vars.get(vr)
        found = f"it is {var.name}, {var.causality.name} of type {type(var).__name__}" if var else "no variable has it"
        expected = "input or parameter" if action == "set" else "variable"
        self.log(f"{self.instance_name}: fmi2{action.capitalize()}{kind.__name__}: value reference {vr!r}: "
                 f"{found}; expected a {kind.__name__} {expected}", Fmi2Status.error)

    def _get_fmu_state(self) -> dict[str, Any]:
        values = {v.name: getattr(self, v.name) for v in self.VARIABLES if v.causality in ("input", "parameter")}
        return {"variables": values, "started": self.started, "model": self.snapshot() if self.started else None}

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> Any:
        """The state of fmi2DeSerializeFMUstate; undecodable bytes become a state that restoring refuses."""
        try:
            return Fmi2Slave._fmu_state_from_bytes(data)
        except Exception as error:  # noqa: BLE001 (nothing may raise into the binding)
            return {"undecodable": _reason(error)}

    def _set_fmu_state(self, state: Any) -> bool:
        """Restore `state`; False when it is refused unread (not a state of this slave: nothing changed)."""
        problem = self._foreign_state(state)
        if problem:
            self.log(f"{self.instance_name}: fmi2SetFMUstate: {problem}; state kept", Fmi2Status.error)
            return False
        try:
            self._restore_fmu_state(state)
        except Exception as error:  # noqa: BLE001 (nothing may raise into the binding)
            self.log(f"{self.instance_name}: fmi2SetFMUstate: {_reason(error)}", Fmi2Status.error)
        self.publish()
        return True

    def _foreign_state(self, state: object) -> str | None:
        """Why `state` is no FMU state of this slave (a str), or None when it is one."""
        if not isinstance(state, dict) or "undecodable" in state:
            return f"not a state of this FMU ({state.get('undecodable') if isinstance(state, dict) else state!r})"
        declared = {v.name for v in self.VARIABLES if v.causality in ("input", "parameter")}
        if set(state) != {"variables", "started", "model"} or set(state["variables"]) != declared:
            return "not a state of this FMU (other keys or variables)"
        return None

    def _restore_fmu_state(self, state: dict[str, Any]) -> None:
        for name, value in state["variables"].items():
            setattr(self, name, value)
        self.started = False
        if state["model"] is not None:
            self.start()
            self.restore(state["model"])
            self.started = True


def _reason(error: BaseException) -> str:
    """The message of a refusal (ValueError), or the type and message of an unexpected exception."""
    return str(error) if isinstance(error, ValueError) else f"internal error {type(error).__name__}: {error}"


class SampledControllerSlave(QAUVSlave):
    """A controller slave sampled once per step; `start()` builds `self.tracker`, the law and its state.

    The tracker has `sample(t, *inputs)` (a sample whose `outputs` are the slave's
    outputs), `advance(sample, h)`, `snapshot()` and `restore()`. The outputs are
    held in their slots of `reals`, where the binding writes those of each step (of
    `step`, or of the compiled step of `step_entry`): zero until
    exitInitializationMode, then the sample at the start time; doStep(t, h)
    samples at t from the inputs at t, outputs it over [t, t + h] and advances the
    tracker to t + h.
    """

    _start_time = 0.0

    def output_values(self) -> Sequence[float]:
        return tuple(self.reals[:self._N_OUTPUTS])

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self._start_time = start_time

    def initialize(self) -> None:
        self.publish_outputs(self.tracker.sample(self._start_time, *self.inputs(self._start_time)).outputs)

    def step(self, t: float, h: float, *inputs: tuple[float, ...]) -> Sequence[float]:
        tracker = self.tracker
        sample = tracker.sample(t, *inputs)
        tracker.advance(sample, h)
        return sample.outputs

    def snapshot(self) -> dict[str, Any]:
        return {"tracker": self.tracker.snapshot(), "outputs": list(self.output_values())}

    def restore(self, snapshot: dict[str, Any]) -> None:
        self.tracker.restore(snapshot["tracker"])
        self.publish_outputs(snapshot["outputs"])
