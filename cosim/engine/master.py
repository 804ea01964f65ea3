"""The fixed-step co-simulation master: load, initialize and step FMI 2.0 and 3.0 co-simulation FMUs.

Coupling at each communication step t -> t + h:
- Jacobi: every FMU gets its inputs from the outputs at t, then all step;
- Gauss-Seidel: the FMUs step one after another in `order`, each getting its
  inputs from the newest outputs (those of FMUs earlier in the order are at t + h).
Initialization: parameters and constant inputs are set, all FMUs enter
initialization mode, and then, in the stepping order, each FMU gets its inputs
(from its sources' current outputs and its input table at the start time) and
leaves initialization mode; row 0 holds the outputs after that. Input tables
give the inputs of the step t -> t + h their value at t.

End: at the stop time, or when an FMU's fmi2DoStep returns fmi2Discard with
fmi2Terminated true. Then, as fmpy and fmusim do, one last row is written at
that FMU's fmi2LastSuccessfulTime with every FMU's outputs as they are then,
and the run ends normally (Run.ended_by names the FMU). Any other failure is a
SimulationError, after every completed row is written; a refusal during
initialization (a parameter or input the FMU rejects) is an InitializationError
(exit code 2: nothing ran).

Values are exchanged through one preallocated buffer of rows: each row holds
every value in its own C type (`qauv.cosim.engine.value_types`): float64 Reals
(column 0 is time), then the FMI 3.0 Int64 and UInt64, Float32, the int32
Integers, Enumerations and Booleans (fmi2Integer, fmi2Boolean) and the narrower
FMI 3.0 integers, so that each FMU's outputs of a type are read by one raw call
straight into the row of the communication point and its inputs set straight
from the row their sources were read into. Strings go
through fmpy's calls into a list of rows beside it. Full chunks of rows go to
the result file as the run goes; run.json beside it holds the units and the
provenance.

The steps themselves run in C (cosim/engine/stepper.c): the transfers and
fmi2DoStep calls of one step are a list of operations built once, and the C
loop runs a chunk of steps through it, handing back the first status that is
not fmi2OK for the master to judge here. It releases the GIL around the calls
into FMUs that run no Python (`Instance.runs_python`), and for the whole chunk
when no FMU of the plan does.

Ctrl-C (SIGINT), SIGTERM and SIGHUP during a run in the main thread raise
Stopped (a KeyboardInterrupt) at the end of the chunk of steps in progress,
after its rows are written, not inside a call into an FMU: an FMU that runs
Python in this interpreter (ours) would otherwise meet it in its own code and
fail with it. Only an FMU whose call does not return is stopped inside it, by
the watchdog of qauv.cosim.engine.interrupts.
"""
import shutil
import time
from collections import namedtuple
from ctypes import Structure, addressof, c_double, c_int32, c_size_t, c_ssize_t, c_uint, c_void_p, cast, sizeof

import numpy as np
from fmpy import extract

from qauv.cosim.engine.instance import Instance, Terminated
from qauv.cosim.engine.interrupts import abandon_run, stops_between_chunks
from qauv.cosim.engine.model_exchange import ModelExchangeInstance
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.provenance import provenance as run_facts
from qauv.cosim.engine.results import MemoryWriter, ResultWriter, Writers, unit_of, write_run_info
from qauv.cosim.engine.row_sinks import EveryNth, Observed, rows_per_output
from qauv.cosim.engine.value_types import SLOTS, value_type
from qauv.errors import BuildError, InitializationError, SimulationError

from . import _stepper  # pyright: ignore[reportAttributeAccessIssue]  (a C extension, no stub)

#: Communication points per chunk written to the result file.
CHUNK = 1000

Run = namedtuple("Run", "path rows sim_time wall_time ended_by result timings", defaults=(None, None, None))
# raw fmi2Get<Type>/fmi2Set<Type> of n values; `offset` (bytes) places them relative to a buffer row;
# `direction`: 'get' or 'set'
_Transfer = namedtuple("_Transfer", "function component vrs n offset instance what direction kind")
_Phase = namedtuple("_Phase", "instances sets steps reads string_sets string_reads")


def run_system(system, result_path, progress=None, provenance=None, timed=False):
    """Check a system, run it, and write its result.csv and run.json.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The FMUs, their parameters and inputs, connections, coupling and times (s).
    result_path : path-like
        The CSV file to write (rows streamed as the run goes); run.json goes beside it.
    progress : callable, optional
        progress(fraction) is called after every chunk of communication points.
    provenance : dict, optional
        Extra entries for run.json (the command line, say).
    timed : bool
        Time every FMI call of the stepping loop (a clock read around each: a little slower).

    Returns
    -------
    Run
        path, rows written, simulated time (s), wall time (s), who ended the run early (or None),
        and with `timed` the seconds spent in the FMUs' functions, {(instance, 'get' | 'set' | 'step'): s}.

    Raises
    ------
    qauv.errors.ConfigurationError
        Before anything runs, naming what in `system` cannot run.
    qauv.errors.SimulationError
        When an FMU fails, after every completed row is on disk.
    """
    plan = make_plan(system)
    return Master(plan, timed).run(result_path, progress, provenance)


class Master:
    """Runs one checked Plan; see the module docstring for the semantics. timed: see run_system."""

    def __init__(self, plan, timed=False):
        self.plan = plan
        self.timed = timed
        self.layout = _Layout(plan)
        self.timings = None
        #: A qauv.cosim.engine.realtime.Pacer holding each step to the wall clock (one step per chunk), or None.
        self.pacer = None

    def run(self, result_path, progress=None, provenance=None, keep=False, unpacked=None, sinks=(),
            output_interval=None, observers=(), pool=None):
        """Run the plan into result_path and run.json; return a Run (see run_system).

        keep: also keep the rows in memory, as Run.result. With result_path None
        nothing is written and the rows are kept. unpacked: {FMU path: folder the
        FMU is already extracted into}, used and left as they are; every other
        FMU is extracted for this run and its folder deleted at the end. sinks:
        callables sink(names, kinds, run.json's content) -> a writer (write, close)
        that gets every block too, e.g. a ROS 2 recording.
        output_interval: result.csv holds every this many s (a multiple of the
        step; row_sinks.EveryNth); None: every step. observers: factories
        f(names, units, kinds) of objects that see every row (row_sinks.Observed).
        pool: an instance_pool.InstancePool from which the FMUs of `unpacked` take
        their instances and to which they give them back (reset), or None.
        """
        plan = self.plan
        started = time.perf_counter()
        thinning = 1 if output_interval is None else rows_per_output(output_interval, plan.step)
        columns = [("time", "s", "Real")] + [
            (f"{i}.{v}", unit_of(plan.instance(i).variables[v]), plan.instance(i).variables[v].type)
            for i, v in plan.record]
        info = {**_run_info(plan, columns, provenance), "output_interval": thinning * plan.step}
        names, units = ([c[k] for c in columns] for k in range(2))
        kinds = "r" + "".join(self.layout.value_type(i, v).csv for i, v in plan.record)
        writer = None
        if result_path is not None:
            writer = ResultWriter(result_path, names, kinds)
            write_run_info(result_path, info)
            writer = EveryNth(writer, thinning) if thinning > 1 else writer
        if sinks:  # every row, whatever result.csv's interval
            writer = Writers([w for w in (writer,) if w is not None] + [sink(names, kinds, info) for sink in sinks])
        if keep or writer is None or result_path is None:
            writer = MemoryWriter(names, units, kinds, then=writer)
        kept = writer if isinstance(writer, MemoryWriter) else None
        if observers:
            writer = Observed(writer, [observer(names, units, kinds) for observer in observers])
        directories, instances, extracted, pooled = dict(unpacked or {}), {}, [], set()
        finished = False
        outcome = "failed"
        try:
            with stops_between_chunks(lambda stopped: abandon_run(stopped, writer, result_path, info)) \
                    as interrupted:
                for p in plan.instances:
                    if p.fmu not in directories:
                        directories[p.fmu] = extract(str(p.fmu))
                        extracted.append(directories[p.fmu])
                    # a pool keeps the co-simulation instances of folders that outlive the run
                    if pool is not None and directories[p.fmu] not in extracted and p.solver is None:
                        instances[p.name] = pool.take(p, directories[p.fmu])
                        pooled.add(p.name)
                    else:
                        kind = Instance if p.solver is None else ModelExchangeInstance
                        instances[p.name] = kind(p, directories[p.fmu])
                rows, end, ended_by = self._simulate(instances, writer, progress, interrupted)
            finished = True
            outcome = "stop time" if ended_by is None else str(ended_by)
        except SimulationError as error:
            outcome = f"failed: {error}"
            raise
        except KeyboardInterrupt as stopped:
            outcome = f"interrupted ({getattr(stopped, 'name', 'SIGINT')})"
            raise
        except OSError as error:  # the result file could not be written (qauv.errors.OutputError)
            outcome = f"failed: {error}"
            raise
        finally:
            for name, instance in instances.items():
                if pool is not None and name in pooled:
                    pool.give(instance, finished)
                else:
                    instance.free(terminate=finished)
            try:
                writer.close()
                writer_error = None
            except OSError as error:  # raised below when it is the run's only error
                writer_error = error
                outcome = f"{outcome}; {error}" if not finished else f"failed: {error}"
            for directory in extracted:
                shutil.rmtree(directory, ignore_errors=True)
            wall = time.perf_counter() - started
            if result_path is not None:
                paced = {"realtime": self.pacer.statistics()} if self.pacer else {}
                write_run_info(result_path, {**info, "ended": outcome, "wall_time_s": round(wall, 3), **paced})
            if writer_error is not None and finished:
                raise writer_error
        return Run(result_path, rows, end - plan.start_time, wall, ended_by,
                   None if kept is None else kept.result(), self.timings)

    def _simulate(self, instances, writer, progress, interrupted):
        """Initialize, step to the stop time or an FMU's end; return (rows written, end time, Terminated or None).
        interrupted(): raises KeyboardInterrupt when Ctrl-C came, checked after each chunk's rows are written."""
        plan, layout = self.plan, self.layout
        chunk = 1 if self.pacer else CHUNK
        buffer = layout.buffer(chunk + 1)
        strings = [[""] * layout.n_strings for _ in range(CHUNK + 1)] if layout.n_strings else None
        base = buffer.ctypes.data
        self._fill_tables(buffer, 0, 1)
        try:
            self._initialize(instances, base, strings)
        except SimulationError as error:
            raise InitializationError(str(error)) from None
        program = _Program(layout.phases(instances, plan.coupling == "gauss-seidel", strings), self.timed)
        rows = self._write(writer, buffer, strings, 0, 1, 0)
        done = 0
        pace = self.pacer.start(plan.step) if self.pacer else None
        try:
            while done < plan.n_steps:
                count = min(chunk, plan.n_steps - done)
                self._fill_tables(buffer, done, count + 1)
                steps, error, ended = self._advance(program, done, count, base)
                rows += self._write(writer, buffer, strings, 1, steps + 1, done + 1, ended and ended.time)
                done += steps
                if pace and not error:  # a paced step is counted before a stop is: run.json's steps are the rows
                    pace(done)
                interrupted()  # before the error: a stopped FMU's failed call is the stop
                if error:
                    raise error
                if ended:
                    return rows, ended.time, ended
                buffer[0] = buffer[steps]
                if strings:
                    strings[0] = list(strings[steps])
                if progress:
                    progress(done / plan.n_steps)
            return rows, plan.stop_time, None
        finally:
            self.timings = program.timings()

    def _initialize(self, instances, row, strings):
        """Set parameters and constant inputs, enter initialization, leave it in order with inputs propagated."""
        plan = self.plan
        t = plan.start_time
        for p in plan.instances:
            instance = instances[p.name]
            _set_values(instance, p.parameters, t, "parameter")
            instance.enter_initialization(t, plan.stop_time)
            _set_values(instance, p.inputs, t, "input")
        phases = self.layout.phases(instances, True, strings, lagged=False)
        for phase in phases:
            _transfer(phase.reads, phase.string_reads, row, t)
        for phase in phases:
            _transfer(phase.sets, phase.string_sets, row, t)
            for instance in phase.instances:
                instance.exit_initialization(t)
            _transfer(phase.reads, phase.string_reads, row, t)

    def _advance(self, program, first, count, base):
        """Steps first .. first+count-1 into buffer rows 1..count; return (steps done, error, Terminated)."""
        t0, h, stride = self.plan.start_time, self.plan.step, self.layout.stride
        k, j = first, 0
        while True:
            k, j, status, exception = program.run(t0, h, first, k, first + count, j, base + stride, stride)
            if k == first + count:
                return count, None, None
            try:
                if exception is not None:
                    raise exception
                program.check(j, status, t0 + k * h, h)
            except SimulationError as error:
                return k - first, error, None
            except Terminated as ended:
                row = base + stride * (k - first + 1)
                try:  # the last row: every FMU's outputs as they are now
                    for phase in program.phases:
                        _transfer(phase.reads, (), row, ended.time)
                        for f in phase.string_reads:
                            f(k - first + 1, ended.time)
                except SimulationError as error:
                    return k - first, error, None
                return k - first + 1, None, ended
            j += 1  # a warning: go on with the next call

    def _fill_tables(self, buffer, first, count):
        """Input-table values at the communication points first .. first+count-1 into buffer rows 0..count-1."""
        times = self.plan.start_time + self.plan.step * np.arange(first, first + count)
        for table, columns in self.layout.tables:
            for values, (view, column) in zip(table.at(times), columns):
                self.layout.view(buffer, view)[:count, column] = values

    def _write(self, writer, buffer, strings, start, stop, first, last_time=None):
        """Rows start..stop-1 of the buffer as communication points first, first+1, ...; `last_time` for the last;
        their number back."""
        n = stop - start
        if n <= 0:
            return 0
        layout = self.layout
        block = np.zeros((n, len(layout.record)))
        for view, (positions, columns) in layout.record_columns.items():
            # Int64 and UInt64 travel as their bits (results.py): exact, where a float64 would round them
            target = block.view(view) if view in _BITS else block
            target[:, positions] = layout.view(buffer, view)[start:stop, columns]
        block[:, 0] = self.plan.start_time + self.plan.step * np.arange(first, first + n)
        if last_time is not None:
            block[-1, 0] = last_time
        cells = [strings[r][column] for r in range(start, stop) for view, column in layout.record
                 if view == "string"] if strings else ()
        writer.write(block, cells)
        return n


class _Layout:
    """Where each value lives in a buffer row, and the transfers of one communication step.

    A row is, per slot type of `value_types.SLOTS` (float64 first: column 0 is
    time, then Reals), the columns of that C type, each group aligned; Strings
    have columns of their own in a list of rows. Each instance's read variables
    of one kind (its recorded ones, then outputs it feeds and are not recorded)
    are a contiguous block; each input table column has a slot of its
    variable's type.
    """

    def __init__(self, plan):
        self.plan = plan
        reads = {i.name: [v for n, v in plan.record if n == i.name] for i in plan.instances}
        for c in plan.connections:
            if c.source_variable not in reads[c.source]:
                reads[c.source].append(c.source_variable)
        self.reads = {}  # (instance, kind) -> variable names, in slot order
        self.slot = {}  # ("out" | "table", instance, name) -> (kind, view, column in its view)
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
        self.tables = []  # (InputTable, [(view, column) per table column])
        for instance in plan.instances:
            if instance.table:
                columns = []
                for variable in instance.table.variables:
                    self.slot["table", instance.name, variable.name] = self._allocate(instance.name, variable.name)
                    columns.append(self.slot["table", instance.name, variable.name][1:])
                self.tables.append((instance.table, columns))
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

    def value_type(self, instance, name):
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

    def buffer(self, rows):
        """A zeroed float64 array of `rows` buffer rows."""
        return np.zeros((rows, self.stride // 8))

    def view(self, buffer, view):
        """The columns of `buffer` of slot type `view` ('f8', 'i4', ...), as an array of that dtype."""
        if view == "f8":
            return buffer
        dtype = np.dtype(view)
        return np.ndarray((len(buffer), self.counts[view]), dtype, buffer, self.starts[view],
                          (self.stride, dtype.itemsize))

    def offset(self, view, column):
        """Byte offset of a slot within a row."""
        return self.starts[view] + np.dtype(view).itemsize * column

    def phases(self, instances, sequential, strings, lagged=True):
        """The _Phase list of one step: one per instance in order (sequential: Gauss-Seidel) or one for all.

        Inputs come from the row being filled when their source is in an earlier
        phase, else (lagged) from the row before it; not lagged: always the same
        row. Input tables are read from the row before (lagged) or the same row.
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
                            string_sets.append(_string_set(instance, self.plan, targets, column, strings,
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
                    string_reads.append(_string_get(instance, self.plan, names, self.slot["out", name, names[0]][2],
                                                    strings))
            phases.append(_Phase([instances[n] for n in group], sets, steps, reads, string_sets, string_reads))
        return phases

    def _input_runs(self, target):
        """Per source (instance, or None for the input table) and kind: the inputs of `target` it feeds,
        as runs [(first source column, [input names])] of consecutive source columns."""
        by_source = {}
        for c in self.plan.connections:
            if c.target == target:
                kind, view, column = self.slot["out", c.source, c.source_variable]
                by_source.setdefault((c.source, (kind, view)), []).append((column, c.target_variable))
        table = self.plan.instance(target).table
        for name in (table.names if table else ()):
            kind, view, column = self.slot["table", target, name]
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
        return _Transfer(function, instance.component, addressof(vrs), len(names), offset, instance,
                         instance.call_name(kind, direction), direction, kind)


class _Op(Structure):
    """One operation of the C stepping loop: the layout of qauv_op in cosim/engine/stepper.c."""
    _fields_ = [("kind", c_int32), ("late", c_int32), ("function", c_void_p), ("component", c_void_p),
                ("vrs", c_void_p), ("n", c_size_t), ("offset", c_ssize_t), ("index", c_ssize_t), ("gil", c_int32),
                ("terminate", c_int32), ("early", c_int32), ("status", c_int32), ("last_time", c_double)]


def check_stepper(stepper=_stepper):
    """Refuse a stepping extension built from another cosim/engine/stepper.c than this master's.

    Parameters
    ----------
    stepper : module
        The extension (qauv.cosim.engine._stepper).

    Raises
    ------
    qauv.errors.BuildError
        Its OP_LAYOUT (the size and field offsets of its qauv_op) is missing or not _Op's: calling it would read
        the operations wrongly (a crash, or wrong numbers), so it must be rebuilt.
    """
    ours = (sizeof(_Op), *(getattr(_Op, field[0]).offset for field in _Op._fields_))
    built = getattr(stepper, "OP_LAYOUT", None)
    if built != ours:
        raise BuildError(f"{stepper.__name__} ({getattr(stepper, '__file__', 'built in')}) was built from another "
                         f"cosim/engine/stepper.c: its operation layout {built} is not {ours}; reinstall qauv "
                         "(pip install .) to rebuild it")


check_stepper()
_TRANSFER, _STEP, _PYTHON, _TRANSFER3, _BOOLEANS3, _STEP3 = 0, 1, 2, 3, 4, 5
#: Slot types whose values a result block carries as their bits (a float64 cannot hold every Int64 or UInt64).
_BITS = ("i8", "u8")
#: The status with which stepper.c stops at an fmi3DoStep that ended the run or returned early.
_STOPPED = -2


class _Program:
    """The calls of one communication step as C operations, in order, and how to judge each one's status.

    Per phase: its input transfers (at t), its String inputs, its fmi2DoStep
    calls, its output transfers (at t + h), its String outputs. With `timed`,
    the C loop adds each call's duration to a per-operation total.
    """

    def __init__(self, phases, timed):
        self.phases = phases
        self._calls, self.checks, ops = [], [], []
        for phase in phases:
            ops += self._transfers(phase.sets, phase.string_sets, late=0)
            for f, c, instance in phase.steps:
                kind = _STEP3 if instance.fmi_version == 3 else _STEP
                ops.append(_Op(kind, 0, cast(f, c_void_p).value, c, gil=instance.runs_python))
                self.checks.append((instance, "step", None))
            ops += self._transfers(phase.reads, phase.string_reads, late=1)
        self.ops = (_Op * len(ops))(*ops)
        self.callables = tuple(self._calls)
        self.seconds = (c_double * len(ops))() if timed else None

    def _transfers(self, transfers, string_transfers, late):
        """The operations of raw transfers, then of String transfers (Python callables); late: at t + h."""
        ops = []
        for t in transfers:
            kind = _TRANSFER if t.instance.fmi_version == 2 else _BOOLEANS3 if t.kind == "boolean" else _TRANSFER3
            ops.append(_Op(kind, late, cast(t.function, c_void_p).value, t.component, t.vrs, t.n, t.offset,
                           gil=t.instance.runs_python))
            self.checks.append((t.instance, t.direction, t.what))
        for f in string_transfers:
            ops.append(_Op(_PYTHON, late, index=len(self._calls)))
            self._calls.append(f)
            self.checks.append((None, None, None))
        return ops

    def run(self, t0, h, first, start, stop, start_op, row0, stride):
        """The C loop over steps start..stop-1 of the chunk that begins at step `first` (row address row0)."""
        return _stepper.run(addressof(self.ops), len(self.ops), t0, h, first, start, stop, start_op, row0, stride,
                            self.callables, 0 if self.seconds is None else addressof(self.seconds))

    def check(self, j, status, t, h):
        """Judge status of operation j at the step from t (s): return on a warning, else raise."""
        instance, kind, what = self.checks[j]
        op = self.ops[j]
        if kind == "step" and op.kind == _STEP3:
            instance.check_step(op.status if status == _STOPPED else status, t,
                                (op.terminate, op.early, op.last_time))
        elif kind == "step":
            instance.check_step(status, t)
        else:
            instance.check(status, what, t + h if self.ops[j].late else t)

    def timings(self):
        """{(instance, 'get' | 'set' | 'step'): seconds in those calls}, or None when not timed."""
        if self.seconds is None:
            return None
        totals = {}
        for (instance, kind, _), seconds in zip(self.checks, self.seconds):
            if instance is not None:
                totals[instance.name, kind] = totals.get((instance.name, kind), 0.0) + seconds
        return totals


def _string_get(instance, plan, names, column, strings):
    """f(row index, t): fmi2GetString of `names` into strings[row][column:]."""
    variables = plan.instance(instance.name).variables
    vrs = [variables[n].valueReference for n in names]
    end = column + len(names)

    def get(row, t):
        values = instance.call("fmi2GetString", t, lambda: instance.slave.getString(vrs))
        strings[row][column:end] = [v.decode("utf-8", "replace") if isinstance(v, bytes) else v or "" for v in values]
    return get


def _string_set(instance, plan, names, column, strings, lag):
    """f(row index, t): fmi2SetString of `names` from strings[row + lag][column:]."""
    variables = plan.instance(instance.name).variables
    vrs = [variables[n].valueReference for n in names]
    end = column + len(names)

    def set_(row, t):
        values = strings[row + lag][column:end]
        instance.call("fmi2SetString", t, lambda: instance.slave.setString(vrs, values))
    return set_


def _transfer(transfers, string_transfers, row, t):
    """Run get or set transfers against buffer row address `row` outside the stepping loop (row index 0)."""
    for transfer in transfers:
        transfer.instance.check(transfer.instance.transfer(transfer, row + transfer.offset), transfer.what, t)
    for f in string_transfers:
        f(0, t)


def _set_values(instance, values, t, what):
    """fmi2Set<Type> each (variable, value) through fmpy; `what`: 'parameter' or 'input' for messages."""
    for variable, value in values:
        instance.call(f"setting {what} {variable.name} = {value!r}", t,
                      lambda: instance.setter(variable.type)([variable.valueReference], [value]))


def _run_info(plan, columns, provenance):
    """run.json's content before the run: the facts (provenance()), columns with units and types, the experiment
    and the FMUs."""
    return {
        **run_facts({i.name: i.fmu for i in plan.instances}, {i.name: i.model for i in plan.instances}),
        **{key: value for key, value in (provenance or {}).items() if value is not None},
        "columns": [{"name": n, "unit": u, "type": t} for n, u, t in columns],
        "start_time": plan.start_time, "stop_time": plan.stop_time, "step": plan.step,
        "coupling": plan.coupling, "order": plan.order,
        "instances": {i.name: {
            "fmu": str(i.fmu), "model": i.model.modelName, "guid": i.model.guid, "version": i.model.version,
            "generation_tool": i.model.generationTool,
            "parameters": {v.name: value for v, value in i.parameters},
            "inputs": {v.name: value for v, value in i.inputs},
            "input_table": None if i.table is None else {"file": str(i.table.path), "columns": list(i.table.names),
                                                         "interpolation": i.table.interpolation},
        } for i in plan.instances},
        "connections": [f"{c.source}.{c.source_variable} -> {c.target}.{c.target_variable}"
                        for c in plan.connections],
    }
