"""Where each exchanged value lives in the master's buffer rows, and the transfers of one communication step.

`ExchangeLayout` places every value a run reads or feeds in a slot of its own C
type (qauv.cosim.engine.value_types) and turns the plan's connections and the
inputs its manipulators feed (qauv.cosim.engine.manipulators: input tables, a
user's own) into the `Phase`s of one step: per phase its input transfers, its
fmi2DoStep calls and its output transfers, which qauv.cosim.engine.stepping
turns into the C loop's operations. Strings travel through fmpy's calls into a
list of rows beside the buffer.
"""
from __future__ import annotations

from collections import namedtuple
from ctypes import addressof, c_uint
from typing import TYPE_CHECKING, Any

import numpy as np

from qauv.cosim.engine.value_types import SLOTS, value_type

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping, Sequence

    from numpy.typing import NDArray

    from qauv.cosim.engine.manipulators import Manipulator
    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.value_types import ValueType

#: A raw fmi2Get<Type>/fmi2Set<Type> of n values; `offset` (bytes) places them relative to a buffer row;
#: `direction`: 'get' or 'set'.
Transfer = namedtuple("Transfer", "function component vrs n offset instance what direction kind")
#: The calls of one phase of a step: its instances, input transfers, steps, output transfers and String ones.
Phase = namedtuple("Phase", "instances sets steps reads string_sets string_reads")


class ExchangeLayout:
    """Where each value lives in a buffer row, and the transfers of one communication step.

    A row is, per slot type of `value_types.SLOTS` (float64 first: column 0 is
    time, then Reals), the columns of that C type, each group aligned; Strings
    have columns of their own in a list of rows. Each instance's read variables
    of one kind (its recorded ones, then outputs it feeds and are not recorded)
    are a contiguous block; each input a manipulator feeds has a slot of its
    variable's type.
    """

    def __init__(self, plan: Plan, manipulators: Sequence[Manipulator] = ()) -> None:
        self.plan = plan
        reads = {i.name: [v for n, v in plan.record if n == i.name] for i in plan.instances}
        for c in plan.connections:
            if c.source_variable not in reads[c.source]:
                reads[c.source].append(c.source_variable)
        self.reads = {}  # (instance, kind) -> variable names, in slot order
        self.slot = {}  # ("out" | "fed", instance, name) -> (kind, view, column in its view)
        self.counts = {view: 0 for view in SLOTS + ("string",)}
        self.counts["f8"] = 1
        # every transfer kind read, in first-use order
        self.kinds = list(dict.fromkeys(self.value_type(i, n).kind for i in reads for n in reads[i]))
        for instance in plan.instances:
            for kind in self.kinds:
                names = [n for n in reads[instance.name] if self.value_type(instance.name, n).kind == kind]
                self.reads[instance.name, kind] = names
                for name in names:
                    self.slot["out", instance.name, name] = self._allocate(instance.name, name)
        self.fed = []  # (Manipulator, [(view, column) per input it feeds])
        self.fed_inputs = {}  # instance -> the names of its inputs that manipulators feed
        for manipulator in manipulators:
            columns = []
            for instance, name in manipulator.inputs():
                self.slot["fed", instance, name] = self._allocate(instance, name)
                self.fed_inputs.setdefault(instance, []).append(name)
                columns.append(self.slot["fed", instance, name][1:])
            if columns:
                self.fed.append((manipulator, columns))
        self.n_strings = self.counts["string"]
        self.starts, size = {}, 0  # view -> byte offset of its first column in a row
        for view in SLOTS:
            self.starts[view] = size
            size += np.dtype(view).itemsize * self.counts[view]
        self.stride = 8 * ((size + 7) // 8)  # bytes, whole float64 columns
        self.record = [("f8", 0)] + [self.slot["out", i, v][1:] for i, v in plan.record]
        # per view: (positions in a result row, columns of the view), for one copy each
        self.record_columns = {}
        for view in SLOTS:
            pairs = [(j, column) for j, (v, column) in enumerate(self.record) if v == view]
            if pairs:
                self.record_columns[view] = tuple(np.array(p) for p in zip(*pairs))
        self.arrays = []  # the value-reference arrays, alive while their addresses are in use

    def value_type(self, instance: str, name: str) -> ValueType:
        """The ValueType of variable `name` of instance `instance` (the plan has checked it is exchanged)."""
        plan = self.plan.instance(instance)
        typed = value_type(plan.fmi_version, plan.variables[name])
        if typed is None:  # make_plan refuses such a connection or record
            raise ValueError(f"{instance}.{name}: the master does not exchange {plan.variables[name].type} variables")
        return typed

    def _allocate(self, instance, name):
        """A new slot for the variable: (kind, view, column)."""
        typed = self.value_type(instance, name)
        view = typed.slot or "string"
        self.counts[view] += 1
        return typed.kind, view, self.counts[view] - 1

    def buffer(self, rows: int) -> NDArray[np.float64]:
        """A zeroed float64 array of `rows` buffer rows."""
        return np.zeros((rows, self.stride // 8))

    def view(self, buffer: NDArray[np.float64], view: str) -> NDArray[Any]:
        """The columns of `buffer` of slot type `view` ('f8', 'i4', ...), as an array of that dtype."""
        if view == "f8":
            return buffer
        dtype = np.dtype(view)
        return np.ndarray((len(buffer), self.counts[view]), dtype, buffer, self.starts[view],
                          (self.stride, dtype.itemsize))

    def offset(self, view: str, column: int) -> int:
        """Byte offset of a slot within a row."""
        return self.starts[view] + np.dtype(view).itemsize * column

    def phases(self, instances: Mapping[str, Any], sequential: bool, strings: list[list[str]] | None,
               lagged: bool = True) -> list[Phase]:
        """The Phase list of one step: one per instance in order (sequential: Gauss-Seidel) or one for all.

        Inputs come from the row being filled when their source is in an earlier
        phase, else (lagged) from the row before it; not lagged: always the same
        row. Fed inputs (manipulators) are read from the row before (lagged) or the same row.
        `instances`: {name: qauv.cosim.engine.instance.Instance} (Any here: that module imports Transfer from this one).
        """
        order = self.plan.order
        groups = [[name] for name in order] if sequential else [list(order)]
        phase_of = {name: g for g, group in enumerate(groups) for name in group}
        stride = self.stride
        phases = []
        for g, group in enumerate(groups):
            sets, steps, reads, string_sets, string_reads = [], [], [], [], []
            for name in group:
                instance = instances[name]
                for source, (kind, view), runs in self._input_runs(name):
                    behind = -stride if lagged and (source is None or phase_of[source] >= g) else 0
                    for column, targets in runs:
                        if kind == "string":
                            string_sets.append(_string_setter(instance, self.plan, targets, column, strings,
                                                           behind and -1))
                        else:
                            sets.append(self._transfer(instance, kind, "set", targets,
                                                       behind + self.offset(view, column)))
                steps.append((instance.do_step, instance.component, instance))
                for kind in self.kinds:
                    names = self.reads.get((name, kind))
                    if names and kind != "string":
                        _, view, column = self.slot["out", name, names[0]]
                        reads.append(self._transfer(instance, kind, "get", names, self.offset(view, column)))
                names = self.reads.get((name, "string"))
                if names:
                    string_reads.append(_string_getter(instance, self.plan, names, self.slot["out", name, names[0]][2],
                                                    strings))
            phases.append(Phase([instances[n] for n in group], sets, steps, reads, string_sets, string_reads))
        return phases

    def _input_runs(self, target):
        """Per source (instance, or None for the manipulators) and kind: the inputs of `target` it feeds,
        as runs [(first source column, [input names])] of consecutive source columns."""
        by_source = {}
        for c in self.plan.connections:
            if c.target == target:
                kind, view, column = self.slot["out", c.source, c.source_variable]
                by_source.setdefault((c.source, (kind, view)), []).append((column, c.target_variable))
        for name in self.fed_inputs.get(target, ()):
            kind, view, column = self.slot["fed", target, name]
            by_source.setdefault((None, (kind, view)), []).append((column, name))
        result = []
        for (source, kind), pairs in by_source.items():
            runs = []
            for column, name in sorted(pairs):
                if runs and column == runs[-1][0] + len(runs[-1][1]):
                    runs[-1][1].append(name)
                else:
                    runs.append((column, [name]))
            result.append((source, kind, runs))
        return result

    def _transfer(self, instance, kind, direction, names, offset):
        variables = self.plan.instance(instance.name).variables
        vrs = (c_uint * len(names))(*[variables[n].valueReference for n in names])
        self.arrays.append(vrs)
        function = instance.function(direction, kind)
        return Transfer(function, instance.component, addressof(vrs), len(names), offset, instance,
                         instance.call_name(kind, direction), direction, kind)


def _string_getter(instance, plan, names, column, strings):
    """f(row index, t): fmi2GetString of `names` into strings[row][column:]."""
    variables = plan.instance(instance.name).variables
    vrs = [variables[n].valueReference for n in names]
    end = column + len(names)

    def get(row, t):
        values = instance.call("fmi2GetString", t, lambda: instance.slave.getString(vrs))
        strings[row][column:end] = [v.decode("utf-8", "replace") if isinstance(v, bytes) else v or "" for v in values]
    return get


def _string_setter(instance, plan, names, column, strings, lag):
    """f(row index, t): fmi2SetString of `names` from strings[row + lag][column:]."""
    variables = plan.instance(instance.name).variables
    vrs = [variables[n].valueReference for n in names]
    end = column + len(names)

    def set_(row, t):
        values = strings[row + lag][column:end]
        instance.call("fmi2SetString", t, lambda: instance.slave.setString(vrs, values))
    return set_


def transfer_now(transfers: Sequence[Transfer], string_transfers: Sequence[Callable[[int, float], None]], row: int,
                 t: float) -> None:
    """Run get or set transfers against a buffer row outside the stepping loop (initialization, the last row).

    Parameters
    ----------
    transfers : list of Transfer
        The raw transfers, each checked as its FMU's call at `t`.
    string_transfers : list of callable
        f(row index, t) of the String transfers, called with row index 0.
    row : int
        The address of the buffer row.
    t : float
        The time of the calls (s), for their messages.
    """
    for transfer in transfers:
        transfer.instance.check(transfer.instance.transfer(transfer, row + transfer.offset), transfer.what, t)
    for f in string_transfers:
        f(0, t)
