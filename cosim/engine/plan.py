"""Check a System against its FMUs' model descriptions and resolve it into a Plan.

Everything the master can know before loading a binary is checked here, so that
a system that cannot run is refused with one line naming the problem
(ConfigurationError, exit code 2) before any FMU runs.
"""
import math
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

from fmpy import read_model_description

from qauv.cosim.engine.input_table import InputTable, read_input_table
from qauv.cosim.engine.model_exchange import interface_of
from qauv.cosim.engine.names import did_you_mean, with_article
from qauv.cosim.engine.system import COUPLINGS, Connection
from qauv.cosim.engine.value_types import FLOAT32_MAX, exchanged_types, value_type
from qauv.errors import ConfigurationError

#: FMI 3.0 features outside fixed-step co-simulation: (test on the model description, what to say). Event mode is
#: the importer's choice (eventModeUsed): an FMU that offers it runs without it.
_FMI3_REFUSED = (
    (lambda m: any(v.type == "Clock" for v in m.modelVariables), "has clocks"),
)
#: The FMI versions read_model accepts.
FMI_VERSIONS = ("2.0", "3.0")
_SETTABLE = ("fixed", "tunable")
#: Used when neither the system nor any FMU's DefaultExperiment gives a start time (s).
DEFAULT_START = 0.0


@dataclass
class InstancePlan:
    """One component resolved: its model description, variables by name and coerced parameters."""

    name: str
    fmu: Path
    model: object  # fmpy ModelDescription
    variables: dict  # name -> fmpy ModelVariable
    parameters: list  # (ModelVariable, value) in the order given
    inputs: list = field(default_factory=list)  # (ModelVariable, value): unconnected inputs held constant
    table: InputTable | None = None  # unconnected inputs from a time table
    solver: object = None  # model_exchange.Solver of a Model Exchange instance; None: co-simulation

    @property
    def fmi_version(self):
        """2 or 3."""
        return 3 if getattr(self.model, "fmiVersion", None) == "3.0" else 2

    def parameter_value(self, name):
        """The value `name` runs with: the one set here or the FMU's start value (as its type)."""
        for variable, value in self.parameters:
            if variable.name == name:
                return value
        variable = self.variables[name]
        return coerce(variable, variable.start, f"{self.name}.{name} start", self.fmi_version)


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

    def check_exportable(self, what, fmi2_only=False, constants=True):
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


def make_plan(system, models=None):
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
    connections = (_default_connections(instances) if system.connections is None
                   else [_check_connection(c, by_name) for c in system.connections])
    _check_inputs(instances, connections)
    return Plan(instances=instances, connections=connections,
                record=_record(system.record, instances, by_name),
                order=_order(system.order, [i.name for i in instances]),
                coupling=system.coupling, start_time=float(start), step=float(step), n_steps=n_steps)


def _experiment(system, instances):
    """(start, stop, step): the system's values; where it gives none, the FMUs' DefaultExperiment.

    Several FMUs declaring different values: the earliest start, the latest stop
    (every FMU's experiment is covered) and the smallest step (no FMU is stepped
    coarser than it asks for). Start defaults to DEFAULT_START; a stop or step
    that neither the system nor any FMU gives is an error.
    """
    declared = {"start": {}, "stop": {}, "step": {}}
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


def coerce(variable, value, what, fmi_version=None):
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
            return {"true": True, "1": True, "false": False, "0": False}[str(value).lower()]
        if kind == "String" and isinstance(value, str):
            return value
    except (ValueError, KeyError, TypeError) as error:
        if isinstance(error, ConfigurationError):
            raise
    raise ConfigurationError(f"{what} = {value!r}: expected a value of type {variable.type}")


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
        The file is missing or a directory, unreadable, or not an FMI 2.0 or 3.0 co-simulation FMU, or an
        FMI 3.0 one that needs more than fixed-step co-simulation (clocks), or it has no binary for this
        platform.
    """
    if fmu.is_dir():
        raise ConfigurationError(f"instance {name}: FMU path {fmu} is a directory, expected an .fmu file")
    if not fmu.is_file():
        raise ConfigurationError(f"instance {name}: FMU file {fmu} does not exist")
    try:
        # fmpy's validation would refuse any input without a start value, also a connected one
        model = read_model_description(str(fmu), validate=False)
    except Exception as error:  # fmpy raises plain Exceptions for malformed FMUs
        detail = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
        raise ConfigurationError(f"instance {name}: {fmu} is not a readable FMU: {detail}") from None
    if model.fmiVersion not in FMI_VERSIONS or (model.coSimulation is None and model.modelExchange is None):
        raise ConfigurationError(f"instance {name}: {fmu} is not an FMI 2.0 or 3.0 co-simulation or Model Exchange "
                                 f"FMU (fmiVersion {model.fmiVersion}, co-simulation "
                                 f"{'yes' if model.coSimulation else 'no'}, Model Exchange "
                                 f"{'yes' if model.modelExchange else 'no'})")
    for refused, what in _FMI3_REFUSED:
        if model.fmiVersion == "3.0" and refused(model):
            raise ConfigurationError(f"instance {name}: {fmu} {what}, which fixed-step co-simulation does not "
                                     "run (docs/fmi3.md §3)")
    _check_binary(name, fmu, model)
    return model


def _check_binary(name, fmu, model):
    """Refuse an FMU that has no binary for this platform (binaries/<platform>/<model identifier>.so)."""
    import zipfile

    from fmpy import platform, platform_tuple, sharedLibraryExtension

    interface = model.coSimulation or model.modelExchange
    if interface is None:  # neither interface: refused where the instance is made, naming that
        return
    folder = platform if model.fmiVersion == "2.0" else platform_tuple
    binary = f"binaries/{folder}/{interface.modelIdentifier}{sharedLibraryExtension}"
    with zipfile.ZipFile(fmu) as archive:
        names = archive.namelist()
    if binary not in names:
        there = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") > 1})
        raise ConfigurationError(f"instance {name}: {fmu} has no binary for this platform ({binary}); it has "
                                 f"{', '.join(there) if there else 'none'}: rebuild or export it for {folder}")


def _setting(instance, variables, name, value, fmi_version):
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


def _input(instance, variables, name, value, fmi_version):
    """(variable, value) of an input the master holds at a constant value."""
    variable = _input_variable(instance, variables, name)
    return variable, coerce(variable, value, f"input {instance}.{name}", fmi_version)


def _input_variable(instance, variables, name, table=None):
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


def _check_scalar(where, variable):
    """ConfigurationError for an FMI 3.0 array variable, which the master does not set."""
    if getattr(variable, "dimensions", None):
        raise ConfigurationError(f"{where}: {variable.name} is a {variable.type} array, which the master does not "
                                 "set (scalars only, docs/fmi3.md §3)")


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
            raise ConfigurationError(f"{text}: no instance {instance!r}{did_you_mean(instance, by_name)} "
                                     f"(instances: {', '.join(by_name)})")
        variable = by_name[instance].variables.get(name)
        if variable is None:
            raise ConfigurationError(f"{text}: {instance} has no variable {name!r}"
                                     f"{did_you_mean(name, by_name[instance].variables)}")
        if variable.causality != causality:
            raise ConfigurationError(f"{text}: {instance}.{name} is {with_article(variable.causality)}, "
                                     f"expected {with_article(causality)}")
        ends.append(variable)
    source, target = ends
    for end, variable in zip((connection.source, connection.target), ends):
        if not exchanged(by_name[end], variable):
            raise ConfigurationError(f"{text}: {_described(by_name[end], variable)} connections are not supported "
                                     f"(only {', '.join(exchanged_types(by_name[end].fmi_version))})")
    versions = [by_name[end].fmi_version for end in (connection.source, connection.target)]
    kinds = [getattr(value_type(v, variable), "kind", None) for v, variable in zip(versions, ends)]
    if kinds[0] != kinds[1] or (versions == [3, 3] and source.type != target.type):
        names = [_described(by_name[end], v) if versions[0] != versions[1] else v.type
                 for end, v in zip((connection.source, connection.target), ends)]
        raise ConfigurationError(f"{text}: types differ ({names[0]} -> {names[1]}); the master connects "
                                 "variables of one type and does not convert (docs/fmi3.md §3)")
    if source.type == target.type == "Enumeration" and _type_name(source) != _type_name(target):
        raise ConfigurationError(f"{text}: enumeration types differ ({_type_name(source)} -> "
                                 f"{_type_name(target)})")
    return connection


def _described(instance, variable):
    """The variable's type as the messages name it: 'Float32', 'Float64 array', 'FMI 2.0 Enumeration'."""
    array = " array" if instance.fmi_version == 3 and getattr(variable, "dimensions", None) else ""
    return f"FMI {instance.model.fmiVersion} {variable.type}{array}"


def exchanged(instance, variable):
    """Whether the master connects and records `variable` of `instance` (an InstancePlan).

    Parameters
    ----------
    instance : InstancePlan
    variable : fmpy.model_description.ModelVariable

    Returns
    -------
    bool
        Whether `qauv.cosim.engine.value_types.value_type` knows it: a scalar of one of the FMI version's
        exchanged types (FMI 3.0: not Binary, Clock or an array).
    """
    return value_type(instance.fmi_version, variable) is not None


def _type_name(variable):
    return getattr(variable.declaredType, "name", None)


def _check_inputs(instances, connections):
    """Each input is fed at most once (connection, constant or table); an unfed input must have a start value."""
    fed = {}
    for instance in instances:
        sources = [(v.name, "a constant") for v, _ in instance.inputs]
        sources += [(name, f"the input table {instance.table.path}") for name in
                    (instance.table.names if instance.table else ())]
        for name, source in sources:
            key = (instance.name, name)
            if key in fed:
                raise ConfigurationError(f"input {instance.name}.{name} is set twice (by {fed[key]} and {source})")
            fed[key] = source
    connected = set()
    for c in connections:
        key = (c.target, c.target_variable)
        if key in fed:
            how = "connected twice (from" if key in connected else "connected and set (by"
            raise ConfigurationError(f"input {c.target}.{c.target_variable} is {how} {fed[key]} and "
                                     f"{c.source}.{c.source_variable})")
        fed[key] = f"{c.source}.{c.source_variable}"
        connected.add(key)
    for instance in instances:
        for variable in instance.variables.values():
            if variable.causality == "input" and (instance.name, variable.name) not in fed and variable.start is None:
                raise ConfigurationError(f"input {instance.name}.{variable.name} is not connected and has no "
                                         "start value")


def _record(names, instances, by_name):
    if names is None:
        return [(i.name, v.name) for i in instances for v in i.variables.values()
                if v.causality == "output" and exchanged(i, v)]
    record = []
    for text in names:
        instance, _, name = text.partition(".")
        if instance not in by_name or name not in by_name[instance].variables:
            known = [f"{i}.{v}" for i in by_name for v in by_name[i].variables]
            raise ConfigurationError(f"record {text!r}: no such variable (expected \"instance.variable\")"
                                     f"{did_you_mean(text, known)}")
        if not exchanged(by_name[instance], by_name[instance].variables[name]):
            types = ", ".join(exchanged_types(by_name[instance].fmi_version))
            raise ConfigurationError(f"record {text!r}: only scalar {types} variables are recorded")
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
