"""Check a System against its FMUs' model descriptions and resolve it into a Plan.

Everything the master can know before loading a binary is checked here, so that
a system that cannot run is refused with one line naming the problem
(ConfigurationError, exit code 2) before any FMU runs.
"""
import math
from dataclasses import dataclass
from pathlib import Path

from fmpy import read_model_description

from qauv.cosim.errors import ConfigurationError
from qauv.cosim.engine.system import Connection

COUPLINGS = ("jacobi", "gauss-seidel")
#: Variable types the master connects and records (the others can only be parameters).
EXCHANGED_TYPES = ("Real",)
_SETTABLE = ("fixed", "tunable")


@dataclass
class InstancePlan:
    """One component resolved: its model description, variables by name and coerced parameters."""

    name: str
    fmu: Path
    model: object  # fmpy ModelDescription
    variables: dict  # name -> fmpy ModelVariable
    parameters: list  # (ModelVariable, value) in the order given

    def parameter_value(self, name):
        """The value `name` runs with: the one set here or the FMU's start value (as its type)."""
        for variable, value in self.parameters:
            if variable.name == name:
                return value
        variable = self.variables[name]
        return coerce(variable, variable.start, f"{self.name}.{name} start")


@dataclass
class Plan:
    """A system that passed every check: instances, connections, recorded variables, steps."""

    instances: list  # InstancePlan, in the system's order
    connections: list  # Connection, validated, explicit or by name
    record: list  # (instance name, variable name), CSV column order
    order: list  # stepping order of instance names
    coupling: str
    start_time: float
    step: float
    n_steps: int

    @property
    def stop_time(self):
        return self.start_time + self.n_steps * self.step

    def instance(self, name):
        return next(i for i in self.instances if i.name == name)


def make_plan(system, models=None):
    """Check `system` against its FMUs' model descriptions and resolve it.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The components, connections and experiment to check.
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
    n_steps = _steps(system.start_time, system.stop_time, system.step)
    if system.coupling not in COUPLINGS:
        raise ConfigurationError(f"coupling {system.coupling!r}: expected one of {', '.join(COUPLINGS)}")
    instances = _instances(system.components, dict(models or {}))
    by_name = {i.name: i for i in instances}
    connections = (_default_connections(instances) if system.connections is None
                   else [_check_connection(c, by_name) for c in system.connections])
    _check_inputs(instances, connections)
    return Plan(instances=instances, connections=connections,
                record=_record(system.record, instances, by_name),
                order=_order(system.order, [i.name for i in instances]),
                coupling=system.coupling, start_time=float(system.start_time),
                step=float(system.step), n_steps=n_steps)


def coerce(variable, value, what):
    """`value` (TOML value or text) as the Python value of the FMI variable's type."""
    kind = variable.type
    try:
        if kind == "Real":
            if isinstance(value, bool):
                raise ValueError
            return float(value)
        if kind in ("Integer", "Enumeration"):
            if isinstance(value, str):
                return int(value)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError
            return value
        if kind == "Boolean":
            if isinstance(value, bool):
                return value
            return {"true": True, "1": True, "false": False, "0": False}[str(value).lower()]
        if kind == "String" and isinstance(value, str):
            return value
    except (ValueError, KeyError, TypeError):
        pass
    raise ConfigurationError(f"{what} = {value!r}: expected a value of type {kind}")


def _steps(start, stop, step):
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


def _instances(components, models):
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
        parameters = [_parameter(name, variables, key, value) for key, value in component.parameters.items()]
        instances.append(InstancePlan(name, fmu, model, variables, parameters))
    return instances


def read_model(name, fmu):
    """The fmpy ModelDescription of FMU file `fmu` of instance `name`.

    Parameters
    ----------
    name : str
        The instance's name, for the error message.
    fmu : pathlib.Path
        The FMU file.

    Returns
    -------
    fmpy.model_description.ModelDescription

    Raises
    ------
    qauv.errors.ConfigurationError
        The file is missing, unreadable, or not an FMI 2.0 co-simulation FMU.
    """
    if not fmu.is_file():
        raise ConfigurationError(f"instance {name}: FMU file {fmu} does not exist")
    try:
        # fmpy's validation would refuse any input without a start value, also a connected one
        model = read_model_description(str(fmu), validate=False)
    except Exception as error:  # fmpy raises plain Exceptions for malformed FMUs
        detail = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
        raise ConfigurationError(f"instance {name}: {fmu} is not a readable FMU: {detail}") from None
    if model.fmiVersion != "2.0" or model.coSimulation is None:
        raise ConfigurationError(f"instance {name}: {fmu} is not an FMI 2.0 co-simulation FMU "
                                 f"(fmiVersion {model.fmiVersion}, co-simulation "
                                 f"{'yes' if model.coSimulation else 'no'})")
    return model


def _parameter(instance, variables, name, value):
    where = f"parameter {instance}.{name}"
    variable = variables.get(name)
    if variable is None:
        raise ConfigurationError(f"{where}: {instance} has no variable {name!r}")
    if variable.causality != "parameter" or variable.variability not in _SETTABLE:
        raise ConfigurationError(f"{where}: {name} is not a settable parameter (causality "
                                 f"{variable.causality}, variability {variable.variability})")
    return variable, coerce(variable, value, where)


def _default_connections(instances):
    """Every output feeds every input of the same name in another instance."""
    outputs = {}
    for instance in instances:
        for variable in instance.variables.values():
            if variable.causality == "output":
                outputs.setdefault(variable.name, []).append(instance)
    connections = []
    for target in instances:
        for variable in target.variables.values():
            if variable.causality != "input":
                continue
            sources = [s for s in outputs.get(variable.name, []) if s is not target]
            if len(sources) > 1:
                raise ConfigurationError(f"input {target.name}.{variable.name} matches outputs of "
                                         f"{', '.join(s.name for s in sources)}: give the connections explicitly")
            if sources:
                connection = Connection(sources[0].name, variable.name, target.name, variable.name)
                connections.append(_check_connection(connection, {s.name: s for s in instances}))
    return connections


def _check_connection(connection, by_name):
    text = (f"connection {connection.source}.{connection.source_variable} -> "
            f"{connection.target}.{connection.target_variable}")
    ends = []
    for instance, name, causality in ((connection.source, connection.source_variable, "output"),
                                      (connection.target, connection.target_variable, "input")):
        if instance not in by_name:
            raise ConfigurationError(f"{text}: no instance {instance!r} (instances: {', '.join(by_name)})")
        variable = by_name[instance].variables.get(name)
        if variable is None:
            raise ConfigurationError(f"{text}: {instance} has no variable {name!r}")
        if variable.causality != causality:
            raise ConfigurationError(f"{text}: {instance}.{name} is an {variable.causality}, expected an {causality}")
        ends.append(variable)
    source, target = ends
    if source.type != target.type:
        raise ConfigurationError(f"{text}: types differ ({source.type} -> {target.type})")
    if source.type not in EXCHANGED_TYPES:
        raise ConfigurationError(f"{text}: {source.type} connections are not supported (only "
                                 f"{', '.join(EXCHANGED_TYPES)})")
    return connection


def _check_inputs(instances, connections):
    """Each input is fed at most once, and an unfed input must have a start value."""
    fed = {}
    for c in connections:
        key = (c.target, c.target_variable)
        if key in fed:
            raise ConfigurationError(f"input {c.target}.{c.target_variable} is connected twice "
                                     f"(from {fed[key]} and {c.source}.{c.source_variable})")
        fed[key] = f"{c.source}.{c.source_variable}"
    for instance in instances:
        for variable in instance.variables.values():
            if variable.causality == "input" and (instance.name, variable.name) not in fed and variable.start is None:
                raise ConfigurationError(f"input {instance.name}.{variable.name} is not connected and has no "
                                         "start value")


def _record(names, instances, by_name):
    if names is None:
        return [(i.name, v.name) for i in instances for v in i.variables.values()
                if v.causality == "output" and v.type in EXCHANGED_TYPES]
    record = []
    for text in names:
        instance, _, name = text.partition(".")
        if instance not in by_name or name not in by_name[instance].variables:
            raise ConfigurationError(f"record {text!r}: no such variable (expected \"instance.variable\")")
        if by_name[instance].variables[name].type not in EXCHANGED_TYPES:
            raise ConfigurationError(f"record {text!r}: only {', '.join(EXCHANGED_TYPES)} variables are recorded")
        if (instance, name) in record:
            raise ConfigurationError(f"record {text!r} is listed twice")
        record.append((instance, name))
    return record


def _order(order, names):
    if order is None:
        return list(names)
    if sorted(order) != sorted(names):
        raise ConfigurationError(f"order {list(order)}: expected each instance once ({', '.join(names)})")
    return list(order)
