"""What the QAUV FMU slaves share: declared interface, error reporting, FMU state.

Runs inside the FMUs, so it uses only the standard library and the copy of
pythonfmu that every pythonfmu FMU carries.

Error convention (see fmus/native/python_loader.c): a refused call logs the
reason with status error and keeps the state, and the FMU's loader reports it
as fmi2Error; doStep also returns False. Nothing raises into pythonfmu: it
turns an exception into fmi2Fatal and frees the slave's Python objects twice.
"""
import math
from collections import namedtuple
from functools import partial

from pythonfmu import Boolean, DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

#: One interface variable: Python type (float, int, bool), causality
#: ('parameter', 'input', 'output'), unit ('' for none), description, start.
Var = namedtuple("Var", "name type causality unit description start")

_KINDS = {float: Real, int: Integer, bool: Boolean}
#: What a refused fmi2Get<kind> returns: pythonfmu reads one value per value reference.
_FILLER = {Real: math.nan, Integer: 0, Boolean: False}
_VARIABILITY = {"parameter": Fmi2Variability.fixed, "input": Fmi2Variability.continuous,
                "output": Fmi2Variability.continuous}

#: The paper's scenario: 600 s at a 0.01 s communication step.
PAPER_EXPERIMENT = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=0.01)


def real(name, causality, unit, description, start=0.0):
    return Var(name, float, causality, unit, description, float(start))


class QAUVSlave(Fmi2Slave):
    """A pythonfmu slave whose interface is the class attribute VARIABLES.

    Parameters and inputs are attributes of the instance under their FMI names;
    outputs are read through `output_getters()`, defined by the subclass.
    Until exitInitializationMode the outputs show what the parameters imply.
    Subclasses implement `start()` (build the model from the parameters),
    optionally `initialize()` (outputs from the inputs at exitInitializationMode),
    `step(t, h)` (may raise ValueError: the step is refused and the state kept)
    and `snapshot()`/`restore()` of their internal state.
    """

    VARIABLES = ()
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        outputs = self.output_getters()
        for var in self.VARIABLES:
            if var.causality != "output":
                setattr(self, var.name, var.start)
            getter = outputs.get(var.name)
            self.register_variable(_KINDS[var.type](
                var.name, causality=getattr(Fmi2Causality, var.causality),
                variability=_VARIABILITY[var.causality], description=var.description,
                start=None if var.causality == "output" else var.start, getter=getter))
        self._inputs = tuple(v.name for v in self.VARIABLES if v.causality == "input")
        self._getters = {kind: {} for kind in _FILLER}
        self._setters = {kind: {} for kind in _FILLER}
        for vr, var in self.vars.items():
            self._getters[type(var)][vr] = var.getter
            if var.causality != Fmi2Causality.output:
                self._setters[type(var)][vr] = partial(setattr, self, var.name)
        self.started = False

    def output_getters(self):
        """{output name: function returning its value}."""
        raise NotImplementedError

    def parameters(self):
        """{parameter name: value} as set by the importer."""
        return {v.name: getattr(self, v.name) for v in self.VARIABLES if v.causality == "parameter"}

    def initialize(self):
        """After start() at exitInitializationMode: compute outputs from the inputs then present (default: none)."""

    def check_inputs(self, time):
        """Raise ValueError naming the first input that is NaN or infinite."""
        for name in self._inputs:
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"input {name} = {value!r} at t = {time!r} s: expected a finite number")

    def exit_initialization_mode(self):
        try:
            for name, value in self.parameters().items():
                if isinstance(value, float) and not math.isfinite(value):
                    raise ValueError(f"parameter {name} = {value!r}: expected a finite number")
            self.start()
            self.initialize()
        except Exception as error:  # noqa: BLE001 (nothing may raise into pythonfmu)
            self.log(f"{self.instance_name}: {_reason(error)}", Fmi2Status.error)
            return
        self.started = True

    def do_step(self, current_time, step_size):
        if not self.started:
            self.log("doStep called before exitInitializationMode", Fmi2Status.error)
            return False
        try:
            self.check_inputs(current_time)
            self.step(current_time, step_size)
        except Exception as error:  # noqa: BLE001 (nothing may raise into pythonfmu)
            self.log(f"{self.instance_name}: {_reason(error)}; step refused, state kept", Fmi2Status.error)
            return False
        return True

    # fmi2Get/fmi2Set: one dictionary look-up and call per value reference (pythonfmu's own
    # versions test each variable's class); an unknown or mistyped value reference is logged,
    # not raised, so that the loader reports fmi2Error (see the module docstring).
    def get_real(self, vrs):
        return self._get(Real, vrs)

    def get_integer(self, vrs):
        return self._get(Integer, vrs)

    def get_boolean(self, vrs):
        return self._get(Boolean, vrs)

    def set_real(self, vrs, values):
        self._set(Real, vrs, values)

    def set_integer(self, vrs, values):
        self._set(Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set(Boolean, vrs, values)

    def _get(self, kind, vrs):
        getters = self._getters[kind]
        try:
            return [getters[vr]() for vr in vrs]
        except KeyError as missing:
            self._refuse_access("get", kind, missing.args[0])
            return [_FILLER[kind]] * len(vrs)

    def _set(self, kind, vrs, values):
        setters = self._setters[kind]
        for vr, value in zip(vrs, values):
            setter = setters.get(vr)
            if setter is None:
                self._refuse_access("set", kind, vr)
                return
            setter(value)

    def _refuse_access(self, action, kind, vr):
        var = self.vars.get(vr)
        found = f"it is {var.name}, {var.causality.name} of type {type(var).__name__}" if var else "no variable has it"
        expected = "input or parameter" if action == "set" else "variable"
        self.log(f"{self.instance_name}: fmi2{action.capitalize()}{kind.__name__}: value reference {vr!r}: "
                 f"{found}; expected a {kind.__name__} {expected}", Fmi2Status.error)

    def _get_fmu_state(self):
        values = {v.name: getattr(self, v.name) for v in self.VARIABLES if v.causality != "output"}
        return {"variables": values, "started": self.started, "model": self.snapshot() if self.started else None}

    @staticmethod
    def _fmu_state_from_bytes(data):
        """The state of fmi2DeSerializeFMUstate; undecodable bytes become a state that restoring refuses."""
        try:
            return Fmi2Slave._fmu_state_from_bytes(data)
        except Exception as error:  # noqa: BLE001 (nothing may raise into pythonfmu)
            return {"undecodable": _reason(error)}

    def _set_fmu_state(self, state):
        try:
            self._restore_fmu_state(state)
        except Exception as error:  # noqa: BLE001 (a corrupt serialized state, say)
            self.log(f"{self.instance_name}: fmi2SetFMUstate: {_reason(error)}", Fmi2Status.error)

    def _restore_fmu_state(self, state):
        for name, value in state["variables"].items():
            setattr(self, name, value)
        self.started = False
        if state["model"] is not None:
            self.start()
            self.restore(state["model"])
            self.started = True


def _reason(error):
    """The message of a refusal (ValueError), or the type and message of an unexpected exception."""
    return str(error) if isinstance(error, ValueError) else f"internal error {type(error).__name__}: {error}"
