"""Who changes the values the FMUs see (libcosim's manipulators), beside the connections.

A manipulator gives the master values at two moments:

- at initialization, start values per instance (`start_values`): its parameters
  before fmi2EnterInitializationMode, its inputs held constant after it;
- at every communication point, the values of the unconnected inputs it feeds
  (`inputs`, `values`): each such input has a slot of its own in the master's
  rows (qauv.cosim.engine.exchange_layout), filled a chunk of steps at a time and
  set by the stepping loop like a connected input.

The plan's settings (`--set`, a system file's parameters and constant inputs)
are `StartValues`, each input table is an `InputTableFeed`; a user adds their
own through `Master(plan, manipulators=...)` (docs/python-api.md). A connected
input is the connection's: an FMU between the two changes it.
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Literal

from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from qauv.cosim.engine.input_table import InputTable
    from qauv.cosim.engine.plan import Plan

#: When a start value is set: 'parameter' before initialization mode, 'input' in it.
Stage = Literal["parameter", "input"]


class Manipulator:
    """Changes nothing; subclasses override what they change."""

    def start_values(self, instance: str, stage: Stage) -> Sequence[tuple[Any, Any]]:
        """(model-description variable, value) pairs to set on `instance` at initialization, at `stage`."""
        return ()

    def inputs(self) -> Sequence[tuple[str, str]]:
        """The (instance, input name) pairs this feeds at every communication point; unconnected inputs only."""
        return ()

    def values(self, times: NDArray[np.float64]) -> Sequence[NDArray[Any]]:
        """The values of `inputs()` at the communication points `times` (s): one array of len(times) per input."""
        return ()


class StartValues(Manipulator):
    """The plan's parameters and constant inputs of each instance (system file, `--set`)."""

    def __init__(self, plan: Plan) -> None:
        self.by_instance = {p.name: {"parameter": p.parameters, "input": p.inputs} for p in plan.instances}

    def start_values(self, instance: str, stage: Stage) -> Sequence[tuple[Any, Any]]:
        return self.by_instance[instance][stage]


class InputTableFeed(Manipulator):
    """The input table of one instance (qauv.cosim.engine.input_table): its columns at every communication point."""

    def __init__(self, instance: str, table: InputTable) -> None:
        self.instance, self.table = instance, table

    def inputs(self) -> Sequence[tuple[str, str]]:
        return [(self.instance, name) for name in self.table.names]

    def values(self, times: NDArray[np.float64]) -> Sequence[NDArray[Any]]:
        return self.table.at(times)


def plan_manipulators(plan: Plan, extra: Sequence[Manipulator] = ()) -> list[Manipulator]:
    """The plan's own manipulators (its start values, its input tables) and then `extra`, the inputs `extra` feeds
    checked: each an unconnected input of an instance of the plan, fed by one manipulator only.

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the instance and input, and why it cannot be fed.
    """
    own: list[Manipulator] = [StartValues(plan)]
    own += [InputTableFeed(p.name, p.table) for p in plan.instances if p.table is not None]
    fed = {pair for m in own for pair in m.inputs()}
    connected = {(c.target, c.target_variable) for c in plan.connections}
    names = {p.name for p in plan.instances}
    for manipulator in extra:
        for instance, name in manipulator.inputs():
            what = f"manipulator {type(manipulator).__name__}: input {instance}.{name}"
            if instance not in names:
                raise ConfigurationError(f"{what}: no instance {instance!r} (the plan has {', '.join(sorted(names))})")
            variable = plan.instance(instance).variables.get(name)
            if variable is None or variable.causality != "input":
                raise ConfigurationError(f"{what}: {instance} has no input {name!r}")
            if (instance, name) in connected:
                raise ConfigurationError(f"{what}: the input is connected (expected an unconnected input)")
            if (instance, name) in fed:
                raise ConfigurationError(f"{what}: the input is already fed (by an input table or manipulator)")
            fed.add((instance, name))
    return [*own, *extra]
