"""Check a System against its FMUs' model descriptions and resolve it into a Plan.

Everything the master can know before loading a binary is checked here, so that
a system that cannot run is refused with one line naming the problem
(ConfigurationError, exit code 2) before any FMU runs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qauv.cosim.engine.fmu_files import read_model
from qauv.cosim.engine.input_table import InputTable, read_input_table
from qauv.cosim.engine.interfaces import interface_of
from qauv.cosim.engine.names import did_you_mean
from qauv.cosim.engine.plan_links import check_connection, check_inputs, default_connections, recorded, stepping_order
from qauv.cosim.engine.system import COUPLINGS
from qauv.cosim.engine.value_types import FLOAT32_MAX, exchanged_types, value_type
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from fmpy.model_description import ModelDescription, ModelVariable

    from qauv.cosim.engine.interfaces import Solver
    from qauv.cosim.engine.system import Component, Connection, System

_SETTABLE = ("fixed", "tunable")
#: Used when neither the system nor any FMU's DefaultExperiment gives a start time (s).
DEFAULT_START = 0.0
#: The texts a Boolean takes (any case), and their values.
BOOLEAN_TEXTS = {"true": True, "1": True, "false": False, "0": False}


@dataclass
class InstancePlan:
    """One component resolved: its model description, variables by name and coerced parameters."""

    name: str
    fmu: Path
    model: ModelDescription  # fmpy's
    variables: dict[str, ModelVariable]  # name -> fmpy ModelVariable
    parameters: list[tuple[ModelVariable, float | int | bool | str]]  # (ModelVariable, value) in the order given
    # (ModelVariable, value): unconnected inputs held constant
    inputs: list[tuple[ModelVariable, float | int | bool | str]] = field(default_factory=list)
    table: InputTable | None = None  # unconnected inputs from a time table
    solver: Solver | None = None  # interfaces.Solver of a Model Exchange instance; None: co-simulation

    @property
    def fmi_version(self) -> int:
        """2 or 3."""
        return 3 if getattr(self.model, "fmiVersion", None) == "3.0" else 2

    def parameter_value(self, name: str) -> float | int | bool | str:
        """The value `name` runs with: the one set here or the FMU's start value (as its type)."""
        for variable, value in self.parameters:
            if variable.name == name:
                return value
        variable = self.variables[name]
        return coerce(variable, variable.start, f"{self.name}.{name} start", self.fmi_version)


@dataclass
class Plan:
    """A system that passed every check: instances, connections, recorded variables, steps."""

    instances: list[InstancePlan]  # in the system's order
    connections: list[Connection]  # validated, explicit or by name
    record: list[tuple[str, str]]  # (instance name, variable name), CSV column order
    order: list[str]  # stepping order of instance names
    coupling: str
    start_time: float
    step: float
    n_steps: int

    @property
    def stop_time(self) -> float:
        return self.start_time + self.n_steps * self.step

    def instance(self, name: str) -> InstancePlan:
        return next(i for i in self.instances if i.name == name)

    def check_exportable(self, what: str, fmi2_only: bool = False, constants: bool = True) -> None:
        """ConfigurationError when an instance's inputs come from an input table, or (not `constants`) are held
        constant by the master, which `what` cannot carry, or (`fmi2_only`) when an instance is an FMI 3.0 FMU.

        A constant input is carried as its start value (an SSP parameter binding, an OSP initial value): an
        unconnected input keeps the value set before initialization.
        """
        for i in self.instances:
            if fmi2_only and i.model.fmiVersion != "2.0":
                raise ConfigurationError(f"{what}: instance {i.name} is an FMI {i.model.fmiVersion} FMU ({i.fmu}); "
                                         f"{what} holds FMI 2.0 FMUs only (docs/fmi3.md §3)")
            names = ([] if constants else [v.name for v, _ in i.inputs]) + (list(i.table.names) if i.table else [])
            if names:
                raise ConfigurationError(f"{what}: instance {i.name} has inputs set by the master "
                                         f"({', '.join(names)}), which {what} cannot carry; connect them "
                                         "or run the system with `qauv run`")


def make_plan(system: System, models: Mapping[Path, ModelDescription] | None = None) -> Plan:
    """Check `system` against its FMUs' model descriptions and resolve it.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The components, connections and experiment to check (times left None:
        the FMUs' DefaultExperiment, see `_experiment`).
    models : dict, optional
        {FMU path: fmpy ModelDescription} already read with `read_model`, so that a
        reader that needed them does not read them again; the others are read here.

    Returns
    -------
    Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the first problem found.
    """
    if system.coupling not in COUPLINGS:
        raise ConfigurationError(f"coupling {system.coupling!r}: expected one of {', '.join(COUPLINGS)}")
    instances = _instances(system.components, dict(models or {}))
    start, stop, step = _experiment(system, instances)
    n_steps = _steps(start, stop, step)
    by_name = {i.name: i for i in instances}
    connections = (default_connections(instances) if system.connections is None
                   else [check_connection(c, by_name) for c in system.connections])
    check_inputs(instances, connections)
    return Plan(instances=instances, connections=connections,
                record=recorded(system.record, instances, by_name),
                order=stepping_order(system.order, [i.name for i in instances]),
                coupling=system.coupling, start_time=float(start), step=float(step), n_steps=n_steps)


def _experiment(system: System, instances: Sequence[InstancePlan]) -> tuple[float, ...]:
    """(start, stop, step): the system's values; where it gives none, the FMUs' DefaultExperiment.

    Several FMUs declaring different values: the earliest start, the latest stop
    (every FMU's experiment is covered) and the smallest step (no FMU is stepped
    coarser than it asks for). Start defaults to DEFAULT_START; a stop or step
    that neither the system nor any FMU gives is an error.
    """
    declared: dict[str, dict[str, float]] = {"start": {}, "stop": {}, "step": {}}
    for i in instances:
        experiment = i.model.defaultExperiment
        for key, attribute in (("start", "startTime"), ("stop", "stopTime"), ("step", "stepSize")):
            text = getattr(experiment, attribute, None) if experiment is not None else None
            if text is not None:
                try:
                    declared[key][i.name] = float(text)
                except ValueError:
                    raise ConfigurationError(f"instance {i.name}: DefaultExperiment {attribute} = {text!r}: "
                                             "expected a number (s)") from None
    rules = {"start": min, "stop": max, "step": min}
    values = []
    for key, given in (("start", system.start_time), ("stop", system.stop_time), ("step", system.step)):
        if given is None and declared[key]:
            given = rules[key](declared[key].values())
        elif given is None and key == "start":
            given = DEFAULT_START
        elif given is None:
            name = "stop_time" if key == "stop" else "step"
            raise ConfigurationError(f"no {name}: the system gives none and no FMU's DefaultExperiment declares "
                                     f"one (instances: {', '.join(i.name for i in instances)})")
        values.append(given)
    return tuple(values)


def coerce(variable: ModelVariable, value: Any, what: str, fmi_version: int | None = None) -> float | int | bool | str:
    """`value` (TOML value or text) as the Python value of the FMI variable's type.

    An Enumeration takes its integer value or the name of one of its items. Integers must lie in their type's
    range (an Enumeration: int32 in FMI 2.0, int64 in FMI 3.0; `fmi_version` None: FMI 3.0's range), a Float32
    within its finite range.
    """
    kind = variable.type
    typed = value_type(2 if kind in ("Real", "Integer") or (kind == "Enumeration" and fmi_version == 2) else 3,
                       variable)
    try:
        kind = {"Float64": "Real", "Float32": "Real"}.get(kind, "Integer" if kind.startswith(("Int", "UInt")) else kind)
        if kind == "Real":
            if isinstance(value, bool):
                raise ValueError
            number = float(value)
            if variable.type == "Float32" and math.isfinite(number) and abs(number) > FLOAT32_MAX:
                raise ValueError
            return number
        if kind == "Enumeration" and isinstance(value, str):
            items = {item.name: int(item.value) for item in getattr(variable.declaredType, "items", [])}
            if value in items:
                return items[value]
        if kind in ("Integer", "Enumeration"):
            if isinstance(value, str):
                value = int(value)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError
            low, high = (typed.low, typed.high) if typed is not None else (None, None)
            if low is not None and high is not None and not low <= value <= high:
                raise ConfigurationError(f"{what} = {value!r}: out of the range of {variable.type} ({low} .. {high})")
            return value
        if kind == "Boolean":
            if isinstance(value, bool):
                return value
            text = str(value).lower()
            if text in BOOLEAN_TEXTS:
                return BOOLEAN_TEXTS[text]
        if kind == "String" and isinstance(value, str):
            return value
    except (ValueError, TypeError) as error:
        if isinstance(error, ConfigurationError):
            raise
    raise ConfigurationError(f"{what} = {value!r}: expected a value of type {variable.type}")


def _steps(start: float, stop: float, step: float) -> int:
    for name, value in (("start time", start), ("stop time", stop), ("step", step)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigurationError(f"{name} = {value!r}: expected a finite number (s)")
    if step <= 0:
        raise ConfigurationError(f"step = {step!r} s: expected a communication step > 0")
    if stop <= start:
        raise ConfigurationError(f"stop time = {stop!r} s is not after start time = {start!r} s")
    n = round((stop - start) / step)
    if abs(start + n * step - stop) > 1e-9 * max(1.0, abs(stop)):
        raise ConfigurationError(f"stop time - start time = {stop - start!r} s is not a whole number "
                                 f"of steps of {step!r} s")
    return n


def _instances(components: Sequence[Component], models: dict[Path, ModelDescription]) -> list[InstancePlan]:
    if not components:
        raise ConfigurationError("the system has no components")
    seen = set()
    instances = []
    for component in components:
        name = component.name
        if not name or "." in name or name in seen:
            raise ConfigurationError(f"instance name {name!r}: expected a unique, non-empty name without '.'")
        seen.add(name)
        fmu = Path(component.fmu)
        if fmu not in models:  # each FMU file read once, also when several instances share it
            models[fmu] = read_model(name, fmu)
        model = models[fmu]
        variables = {v.name: v for v in model.modelVariables}
        version = 3 if model.fmiVersion == "3.0" else 2
        settings = [_setting(name, variables, key, value, version) for key, value in component.parameters.items()]
        inputs = [s for s in settings if s[0].causality == "input"]
        inputs += [_input(name, variables, key, value, version) for key, value in component.inputs.items()]
        instance = InstancePlan(name, fmu, model, variables,
                                [s for s in settings if s[0].causality != "input"], inputs,
                                solver=interface_of(name, fmu, model, component.interface, component.solver))
        if component.input_table is not None:
            instance.table = read_input_table(component.input_table, component.interpolation,
                                              partial(_input_variable, name, variables, table=version))
        instances.append(instance)
    return instances


def _setting(instance: str, variables: Mapping[str, ModelVariable], name: str, value: Any,
             fmi_version: int) -> tuple[ModelVariable, float | int | bool | str]:
    """A `parameters` entry: a settable parameter, or an input (then held at `value`)."""
    variable = variables.get(name)
    if variable is not None and variable.causality == "input":
        return _input(instance, variables, name, value, fmi_version)
    where = f"parameter {instance}.{name}"
    if variable is None:
        raise ConfigurationError(f"{where}: {instance} has no variable {name!r}{did_you_mean(name, variables)}")
    if variable.causality != "parameter" or variable.variability not in _SETTABLE:
        raise ConfigurationError(f"{where}: {name} is not a settable parameter or input (causality "
                                 f"{variable.causality}, variability {variable.variability})")
    _check_scalar(where, variable)
    return variable, coerce(variable, value, where, fmi_version)


def _input(instance: str, variables: Mapping[str, ModelVariable], name: str, value: Any,
           fmi_version: int) -> tuple[ModelVariable, float | int | bool | str]:
    """(variable, value) of an input the master holds at a constant value."""
    variable = _input_variable(instance, variables, name)
    return variable, coerce(variable, value, f"input {instance}.{name}", fmi_version)


def _input_variable(instance: str, variables: Mapping[str, ModelVariable], name: str,
                    table: int | None = None) -> ModelVariable:
    """The variable of input `name`; `table`: the FMI version (2, 3) for a column of an input table (numbers only)."""
    where = f"input {instance}.{name}" + (" (input table column)" if table else "")
    variable = variables.get(name)
    if variable is None:
        raise ConfigurationError(f"{where}: {instance} has no variable {name!r}{did_you_mean(name, variables)}")
    if variable.causality != "input":
        raise ConfigurationError(f"{where}: {name} is not an input (causality {variable.causality})")
    _check_scalar(where, variable)
    if table and variable.type == "String":
        raise ConfigurationError(f"{where}: String inputs cannot come from a table; set a constant")
    if table and value_type(table, variable) is None:
        raise ConfigurationError(f"{where}: {variable.type} inputs cannot come from a table (only "
                                 f"{', '.join(t for t in exchanged_types(table) if t != 'String')})")
    return variable


def _check_scalar(where: str, variable: ModelVariable) -> None:
    """ConfigurationError for an FMI 3.0 array variable, which the master does not set."""
    if getattr(variable, "dimensions", None):
        raise ConfigurationError(f"{where}: {variable.name} is a {variable.type} array, which the master does not "
                                 "set (scalars only, docs/fmi3.md §3)")
