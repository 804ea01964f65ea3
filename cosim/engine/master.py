"""The fixed-step co-simulation master: load, initialize and step FMI 2.0 co-simulation FMUs.

Coupling at each communication step t -> t + h:
- Jacobi: every FMU gets its inputs from the outputs at t, then all step;
- Gauss-Seidel: the FMUs step one after another in `order`, each getting its
  inputs from the newest outputs (those of FMUs earlier in the order are at t + h).
Initialization: parameters are set, all FMUs enter initialization mode, and then,
in the stepping order, each FMU gets its inputs from the current outputs of its
sources and leaves initialization mode; row 0 holds the outputs after that.

Values are exchanged through one preallocated buffer of rows: each FMU's outputs
are read straight into the row of the communication point and its inputs set
straight from the row its sources were read into. Full chunks of rows go to the
result file as the run goes.
"""
import shutil
import time
from collections import namedtuple
from ctypes import addressof, c_uint

import numpy as np
from fmpy import extract

from qauv.cosim.errors import SimulationError
from qauv.cosim.engine.instance import Instance
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import ResultWriter, unit_of

#: Communication points per chunk written to the result file.
CHUNK = 1000
_BYTES = 8  # per float64

Run = namedtuple("Run", "path rows sim_time wall_time")
# fmi2GetReal/fmi2SetReal of n values; `offset` (bytes) places them relative to a buffer row
_Transfer = namedtuple("_Transfer", "function component vrs n offset instance")
_Phase = namedtuple("_Phase", "instances sets steps reads")


def run_system(system, result_path, progress=None, wrap=None):
    """Check `system`, run it and write result_path (CSV); return a Run.

    progress(fraction) is called after every chunk; wrap(instance, kind,
    function) may replace each raw FMI function (kind 'get', 'set', 'step') of
    instance `instance`, e.g. to time it. Raises ConfigurationError before
    anything runs, SimulationError (after writing every completed row) when an
    FMU fails.
    """
    plan = make_plan(system)
    return Master(plan, wrap).run(result_path, progress)


class Master:
    """Runs one checked Plan; see the module docstring for the semantics."""

    def __init__(self, plan, wrap=None):
        self.plan = plan
        self.wrap = wrap or (lambda instance, kind, function: function)
        self.layout = _Layout(plan)

    def run(self, result_path, progress=None):
        plan = self.plan
        started = time.perf_counter()
        names = ["time"] + [f"{i}.{v}" for i, v in plan.record]
        units = ["s"] + [unit_of(plan.instance(i).variables[v]) for i, v in plan.record]
        writer = ResultWriter(result_path, names, units)
        directories, instances = {}, {}
        finished = False
        try:
            for p in plan.instances:
                if p.fmu not in directories:
                    directories[p.fmu] = extract(str(p.fmu))
                instances[p.name] = Instance(p, directories[p.fmu])
            rows = self._simulate(instances, writer, progress)
            finished = True
        finally:
            for instance in instances.values():
                instance.free(terminate=finished)
            writer.close()
            for directory in directories.values():
                shutil.rmtree(directory, ignore_errors=True)
        return Run(result_path, rows, plan.n_steps * plan.step, time.perf_counter() - started)

    def _simulate(self, instances, writer, progress):
        """Initialize, step to the stop time; return the number of rows written."""
        plan, layout = self.plan, self.layout
        buffer = np.zeros((CHUNK + 1, layout.width))
        self._initialize(instances, buffer.ctypes.data)
        phases = layout.phases(instances, plan.coupling == "gauss-seidel", self.wrap)
        self._write(writer, buffer[0:1], 0)
        done = 0
        while done < plan.n_steps:
            count = min(CHUNK, plan.n_steps - done)
            steps, error = self._advance(phases, done, count, buffer.ctypes.data)
            self._write(writer, buffer[1:steps + 1], done + 1)
            done += steps
            if error:
                raise error
            buffer[0] = buffer[steps]
            if progress:
                progress(done / plan.n_steps)
        return done + 1

    def _initialize(self, instances, row):
        """Set parameters, enter initialization, then leave it in order with inputs propagated; fill `row`."""
        plan = self.plan
        t = plan.start_time
        for p in plan.instances:
            instance = instances[p.name]
            instance.call("fmi2SetupExperiment", t, lambda: instance.slave.setupExperiment(
                startTime=t, stopTime=plan.stop_time))
            _set_parameters(instance, p.parameters, t)
            instance.call("fmi2EnterInitializationMode", t, instance.slave.enterInitializationMode)
        phases = self.layout.phases(instances, True, self.wrap, lagged=False)
        for phase in phases:
            _transfer(phase.reads, row, "fmi2GetReal", t)
        for phase in phases:
            _transfer(phase.sets, row, "fmi2SetReal", t)
            for instance in phase.instances:
                instance.call("fmi2ExitInitializationMode", t, instance.slave.exitInitializationMode)
            _transfer(phase.reads, row, "fmi2GetReal", t)

    def _advance(self, phases, first, count, base):
        """Steps first .. first+count-1 into buffer rows 1..count; return (steps done, error or None)."""
        t0, h = self.plan.start_time, self.plan.step
        stride = self.layout.width * _BYTES
        row = base + stride
        k = first
        try:
            for k in range(first, first + count):
                t = t0 + k * h
                for phase in phases:
                    for f, c, vrs, n, offset, instance in phase.sets:
                        status = f(c, vrs, n, row + offset)
                        if status:
                            instance.check(status, "fmi2SetReal", t)
                    for f, c, instance in phase.steps:
                        status = f(c, t, h, 1)
                        if status:
                            instance.check(status, "fmi2DoStep", t)
                    for f, c, vrs, n, offset, instance in phase.reads:
                        status = f(c, vrs, n, row + offset)
                        if status:
                            instance.check(status, "fmi2GetReal", t + h)
                row += stride
        except SimulationError as error:
            return k - first, error
        return count, None

    def _write(self, writer, rows, first):
        if len(rows):
            rows[:, 0] = self.plan.start_time + self.plan.step * np.arange(first, first + len(rows))
            writer.write(rows[:, self.layout.columns])


class _Layout:
    """Where each value lives in a buffer row, and the transfers of one communication step.

    Column 0 is time; each instance's read variables (its recorded ones, then
    outputs it feeds and are not recorded) are a contiguous block.
    """

    def __init__(self, plan):
        self.plan = plan
        reads = {i.name: [v for n, v in plan.record if n == i.name] for i in plan.instances}
        for c in plan.connections:
            if c.source_variable not in reads[c.source]:
                reads[c.source].append(c.source_variable)
        self.reads = reads
        self.column = {}
        for instance in plan.instances:
            for name in reads[instance.name]:
                self.column[instance.name, name] = len(self.column) + 1
        self.width = len(self.column) + 1
        self.columns = [0] + [self.column[key] for key in plan.record]
        self.arrays = []  # the value-reference arrays, alive while their addresses are in use

    def phases(self, instances, sequential, wrap, lagged=True):
        """The _Phase list of one step: one per instance in order (sequential: Gauss-Seidel) or one for all.

        Inputs come from the row being filled when their source is in an earlier
        phase, else (lagged) from the row before it; not lagged: always the same row.
        """
        order = self.plan.order
        groups = [[name] for name in order] if sequential else [list(order)]
        phase_of = {name: g for g, group in enumerate(groups) for name in group}
        stride = self.width * _BYTES
        phases = []
        for g, group in enumerate(groups):
            sets, steps, reads = [], [], []
            for name in group:
                instance = instances[name]
                for source, runs in self._input_runs(name):
                    behind = -stride if lagged and phase_of[source] >= g else 0
                    for column, targets in runs:
                        sets.append(self._transfer(instance, "set", targets, behind + column * _BYTES, wrap))
                steps.append((wrap(name, "step", instance.do_step), instance.component, instance))
                names = self.reads[name]
                if names:
                    column = self.column[name, names[0]]
                    reads.append(self._transfer(instance, "get", names, column * _BYTES, wrap))
            phases.append(_Phase([instances[n] for n in group], sets, steps, reads))
        return phases

    def _input_runs(self, target):
        """Per source instance, the connected inputs of `target` as runs of consecutive source columns."""
        by_source = {}
        for c in self.plan.connections:
            if c.target == target:
                by_source.setdefault(c.source, []).append((self.column[c.source, c.source_variable],
                                                           c.target_variable))
        result = []
        for source, pairs in by_source.items():
            runs = []
            for column, name in sorted(pairs):
                if runs and column == runs[-1][0] + len(runs[-1][1]):
                    runs[-1][1].append(name)
                else:
                    runs.append((column, [name]))
            result.append((source, runs))
        return result

    def _transfer(self, instance, kind, names, offset, wrap):
        variables = self.plan.instance(instance.name).variables
        vrs = (c_uint * len(names))(*[variables[n].valueReference for n in names])
        self.arrays.append(vrs)
        function = instance.get_real if kind == "get" else instance.set_real
        return _Transfer(wrap(instance.name, kind, function), instance.component, addressof(vrs), len(names),
                         offset, instance)


def _transfer(transfers, row, what, t):
    """Run get or set transfers against buffer row address `row` outside the stepping loop."""
    for f, c, vrs, n, offset, instance in transfers:
        instance.check(f(c, vrs, n, row + offset), what, t)


def _set_parameters(instance, parameters, t):
    setters = {"Real": instance.slave.setReal, "Integer": instance.slave.setInteger,
               "Enumeration": instance.slave.setInteger, "Boolean": instance.slave.setBoolean,
               "String": instance.slave.setString}
    for variable, value in parameters:
        instance.call(f"setting parameter {variable.name} = {value!r}", t,
                      lambda: setters[variable.type]([variable.valueReference], [value]))
