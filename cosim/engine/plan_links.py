"""The links of a plan, checked: its connections (given, or every output to the inputs of its name), which
input each value feeds (once), the variables recorded and the stepping order (used by qauv.cosim.engine.plan).

Each check raises ConfigurationError naming what is wrong and where.
"""
from __future__ import annotations

from qauv.cosim.engine.names import did_you_mean, with_article
from qauv.cosim.engine.system import Connection
from qauv.cosim.engine.value_types import exchanged_types, value_type
from qauv.errors import ConfigurationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping, Sequence
    from typing import Protocol

    from fmpy.model_description import ModelDescription, ModelVariable

    from qauv.cosim.engine.input_table import InputTable

    class _Instance(Protocol):
        """What these checks read of a qauv.cosim.engine.plan.InstancePlan (plan imports this module)."""

        @property
        def name(self) -> str: ...
        @property
        def model(self) -> ModelDescription: ...
        @property
        def variables(self) -> Mapping[str, ModelVariable]: ...
        @property
        def inputs(self) -> Sequence[tuple[ModelVariable, object]]: ...
        @property
        def table(self) -> InputTable | None: ...
        @property
        def fmi_version(self) -> int: ...


def default_connections(instances: Sequence[_Instance]) -> list[Connection]:
    """Every output feeds every input of the same name in another instance."""
    outputs: dict[str, list[_Instance]] = {}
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
                connections.append(check_connection(connection, {s.name: s for s in instances}))
    return connections


def check_connection(connection: Connection, by_name: Mapping[str, _Instance]) -> Connection:
    """`connection` itself once both ends exist, the source is an output and the target an input, both of a type
    the master exchanges and of one type; `by_name`: {instance name: InstancePlan}."""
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


def _described(instance: _Instance, variable: ModelVariable) -> str:
    """The variable's type as the messages name it: 'Float32', 'Float64 array', 'FMI 2.0 Enumeration'."""
    array = " array" if instance.fmi_version == 3 and getattr(variable, "dimensions", None) else ""
    return f"FMI {instance.model.fmiVersion} {variable.type}{array}"


def exchanged(instance: _Instance, variable: ModelVariable) -> bool:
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


def _type_name(variable: ModelVariable) -> str | None:
    return getattr(variable.declaredType, "name", None)


def check_inputs(instances: Sequence[_Instance], connections: Iterable[Connection]) -> None:
    """Each input is fed at most once (connection, constant or table); an unfed input must have a start value."""
    fed: dict[tuple[str, str], str] = {}
    for instance in instances:
        sources = [(v.name, "a constant") for v, _ in instance.inputs]
        sources += [(name, f"the input table {instance.table.path}") for name in  # pyright: ignore[reportOptionalMemberAccess] (only with a table)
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


def recorded(names: Iterable[str] | None, instances: Sequence[_Instance],
             by_name: Mapping[str, _Instance]) -> list[tuple[str, str]]:
    """The (instance, variable) pairs result.csv records: `names` ("instance.variable", each once and exchanged),
    or every exchanged output when `names` is None."""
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


def stepping_order(order: Sequence[str] | None, names: Sequence[str]) -> list[str]:
    """The order in which the instances step (Gauss-Seidel): `order`, each of `names` once, or `names` as given."""
    if order is None:
        return list(names)
    if sorted(order) != sorted(names):
        raise ConfigurationError(f"order {list(order)}: expected each instance once ({', '.join(names)})")
    return list(order)
