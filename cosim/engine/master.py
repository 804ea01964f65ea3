"""The fixed-step co-simulation master: load, initialize and step FMI 2.0 and 3.0 co-simulation FMUs.

Coupling at each communication step t -> t + h:
- Jacobi: every FMU gets its inputs from the outputs at t, then all step;
- Gauss-Seidel: the FMUs step one after another in `order`, each getting its
  inputs from the newest outputs (those of FMUs earlier in the order are at t + h).
Initialization: parameters and constant inputs are set, all FMUs enter
initialization mode, and then, in the stepping order, each FMU gets its inputs
(from its sources' current outputs and the values its manipulators give at the
start time) and leaves initialization mode; row 0 holds the outputs after that.
The manipulators (qauv.cosim.engine.manipulators: the plan's start values and
input tables, a user's own) give the inputs of the step t -> t + h their value
at t.

End: at the stop time, or when an FMU's fmi2DoStep returns fmi2Discard with
fmi2Terminated true. Then, as fmpy and fmusim do, one last row is written at
that FMU's fmi2LastSuccessfulTime with every FMU's outputs as they are then,
and the run ends normally (Run.ended_by names the FMU). Any other failure is a
SimulationError, after every completed row is written; a refusal during
initialization (a parameter or input the FMU rejects) is an InitializationError
(exit code 2: nothing ran).

Values are exchanged through one preallocated buffer of rows
(qauv.cosim.engine.exchange_layout): each row holds
every value in its own C type (`qauv.cosim.engine.value_types`): float64 Reals
(column 0 is time), then the FMI 3.0 Int64 and UInt64, Float32, the int32
Integers, Enumerations and Booleans (fmi2Integer, fmi2Boolean) and the narrower
FMI 3.0 integers, so that each FMU's outputs of a type are read by one raw call
straight into the row of the communication point and its inputs set straight
from the row their sources were read into. Strings go
through fmpy's calls into a list of rows beside it. Full chunks of rows go to
the result file as the run goes; run.json beside it holds the units and the
provenance.

The steps themselves run in C (cosim/engine/stepper.c, driven by
qauv.cosim.engine.stepping): the transfers and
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
from __future__ import annotations

import shutil
import time
from collections import namedtuple
from typing import TYPE_CHECKING

import numpy as np
from fmpy import extract

from qauv.cosim.engine.exchange_layout import ExchangeLayout, transfer_now
from qauv.cosim.engine.instance import Instance, Terminated
from qauv.cosim.engine.interrupts import stops_between_chunks
from qauv.cosim.engine.manipulators import Manipulator, plan_manipulators
from qauv.cosim.engine.model_exchange import ModelExchangeInstance
from qauv.cosim.engine.plan import Plan, make_plan
from qauv.cosim.engine.provenance import run_info
from qauv.cosim.engine.result_writers import MemoryWriter, ResultWriter, abandon_run
from qauv.cosim.engine.results import unit_of, write_run_info
from qauv.cosim.engine.row_sinks import EveryNth, Observed, Progress, RowWriter, RunColumns, rows_per_output
from qauv.cosim.engine.stepping import Program
from qauv.errors import InitializationError, SimulationError

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping, Sequence
    from os import PathLike
    from pathlib import Path

    from qauv.cosim.engine.instance_pool import InstancePool
    from qauv.cosim.engine.realtime import Pacer
    from qauv.cosim.engine.system import System

#: Communication points per chunk written to the result file.
CHUNK = 1000

#: What Master.run gives back; `info` is run.json's content as the run ended (also when none was written).
Run = namedtuple("Run", "path rows sim_time wall_time ended_by result timings info", defaults=(None, None, None, None))
#: Slot types whose values a result block carries as their bits (a float64 cannot hold every Int64 or UInt64).
_BITS = ("i8", "u8")


def run_system(system: System, result_path: str | PathLike[str] | None,
               progress: Callable[[float], object] | None = None, provenance: Mapping[str, object] | None = None,
               timed: bool = False) -> Run:
    """Check a system, run it, and write its result.csv and run.json.

    Parameters
    ----------
    system : qauv.cosim.engine.system.System
        The FMUs, their parameters and inputs, connections, coupling and times (s).
    result_path : path-like or None
        The CSV file to write (rows streamed as the run goes); run.json goes beside it. None: the rows are kept.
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
    """Runs one checked Plan; see the module docstring for the semantics. timed: see run_system. manipulators:
    qauv.cosim.engine.manipulators.Manipulator objects that change values beside the plan's own (checked here:
    ConfigurationError naming an input they cannot feed)."""

    def __init__(self, plan: Plan, timed: bool = False, manipulators: Sequence[Manipulator] = ()) -> None:
        self.plan = plan
        self.timed = timed
        self.manipulators = plan_manipulators(plan, manipulators)
        self.layout = ExchangeLayout(plan, self.manipulators)
        self.timings: dict[tuple[str, str], float] | None = None
        #: A qauv.cosim.engine.realtime.Pacer holding each step to the wall clock (one step per chunk), or None.
        self.pacer: Pacer | None = None

    def run(self, result_path: str | PathLike[str] | None, progress: Callable[[float], object] | None = None,
            provenance: Mapping[str, object] | None = None, keep: bool = False,
            unpacked: Mapping[Path, str | PathLike[str]] | None = None, output_interval: float | None = None,
            observers: Sequence[Callable[[RunColumns], RowWriter]] = (), pool: InstancePool | None = None) -> Run:
        """Run the plan into result_path and run.json; return a Run (see run_system).

        progress: progress(fraction) after each block of rows (an observer, row_sinks.Progress).
        keep: also keep the rows in memory, as Run.result. With result_path None
        nothing is written and the rows are kept. unpacked: {FMU path: folder the
        FMU is already extracted into}, used and left as they are; every other
        FMU is extracted for this run and its folder deleted at the end.
        output_interval: result.csv holds every this many s (a multiple of the
        step; row_sinks.EveryNth); None: every step. observers: factories
        f(row_sinks.RunColumns) of objects that see every row whatever result.csv's
        interval (write(rows, strings), close(); row_sinks.Observed): the figures'
        data, a summary, a ROS 2 recording. pool: an instance_pool.InstancePool
        from which the FMUs of `unpacked` take their instances and to which they
        give them back (reset), or None.
        """
        plan = self.plan
        started = time.perf_counter()
        thinning = 1 if output_interval is None else rows_per_output(output_interval, plan.step)
        columns = [("time", "s", "Real")] + [
            (f"{i}.{v}", unit_of(plan.instance(i).variables[v]), plan.instance(i).variables[v].type)
            for i, v in plan.record]
        info = {**run_info(plan, columns, provenance), "output_interval": thinning * plan.step}
        names, units = ([c[k] for c in columns] for k in range(2))
        kinds = "r" + "".join(self.layout.value_type(i, v).csv for i, v in plan.record)
        writer = None
        if result_path is not None:
            writer = ResultWriter(result_path, names, kinds)
            write_run_info(result_path, info)
            writer = EveryNth(writer, thinning) if thinning > 1 else writer
        if keep or writer is None or result_path is None:
            writer = MemoryWriter(names, units, kinds, then=writer)
        kept = writer if isinstance(writer, MemoryWriter) else None
        watching = [observer(RunColumns(names, units, kinds, info)) for observer in observers]
        watching += [Progress(progress, plan.n_steps)] if progress else []
        if watching:
            writer = Observed(writer, watching)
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
                rows, end, ended_by = self._simulate(instances, writer, interrupted)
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
            paced = {"realtime": self.pacer.statistics()} if self.pacer else {}
            info = {**info, "ended": outcome, "wall_time_s": round(wall, 3), **paced}
            if result_path is not None:
                write_run_info(result_path, info)
            if writer_error is not None and finished:
                raise writer_error
        return Run(result_path, rows, end - plan.start_time, wall, ended_by,
                   None if kept is None else kept.result(), self.timings, info)

    def _simulate(self, instances, writer, interrupted):
        """Initialize, step to the stop time or an FMU's end; return (rows written, end time, Terminated or None).
        interrupted(): raises KeyboardInterrupt when Ctrl-C came, checked after each chunk's rows are written."""
        plan, layout = self.plan, self.layout
        chunk = 1 if self.pacer else CHUNK
        buffer = layout.buffer(chunk + 1)
        strings = [[""] * layout.n_strings for _ in range(CHUNK + 1)] if layout.n_strings else None
        base = buffer.ctypes.data
        self._fill_inputs(buffer, 0, 1)
        try:
            self._initialize(instances, base, strings)
        except SimulationError as error:
            raise InitializationError(str(error)) from None
        program = Program(layout.phases(instances, plan.coupling == "gauss-seidel", strings), self.timed)
        rows = self._write(writer, buffer, strings, 0, 1, 0)
        done = 0
        pace = self.pacer.start(plan.step) if self.pacer else None
        try:
            while done < plan.n_steps:
                count = min(chunk, plan.n_steps - done)
                self._fill_inputs(buffer, done, count + 1)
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
            return rows, plan.stop_time, None
        finally:
            self.timings = program.timings()

    def _initialize(self, instances, row, strings):
        """Set the manipulators' parameters and constant inputs, enter initialization, leave it in order with inputs
        propagated."""
        plan = self.plan
        t = plan.start_time
        for p in plan.instances:
            instance = instances[p.name]
            _set_start_values(instance, self.manipulators, "parameter", t)
            instance.enter_initialization(t, plan.stop_time)
            _set_start_values(instance, self.manipulators, "input", t)
        phases = self.layout.phases(instances, True, strings, lagged=False)
        for phase in phases:
            transfer_now(phase.reads, phase.string_reads, row, t)
        for phase in phases:
            transfer_now(phase.sets, phase.string_sets, row, t)
            for instance in phase.instances:
                instance.exit_initialization(t)
            transfer_now(phase.reads, phase.string_reads, row, t)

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
                        transfer_now(phase.reads, (), row, ended.time)
                        for f in phase.string_reads:
                            f(k - first + 1, ended.time)
                except SimulationError as error:
                    return k - first, error, None
                return k - first + 1, None, ended
            j += 1  # a warning: go on with the next call

    def _fill_inputs(self, buffer, first, count):
        """The manipulators' input values at the communication points first .. first+count-1 into buffer rows
        0..count-1."""
        times = self.plan.start_time + self.plan.step * np.arange(first, first + count)
        for manipulator, columns in self.layout.fed:
            for values, (view, column) in zip(manipulator.values(times), columns):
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


def _set_start_values(instance, manipulators, stage, t):
    """fmi2Set<Type> each start value the manipulators give `instance` at `stage` ('parameter' or 'input') through
    fmpy."""
    for variable, value in (pair for m in manipulators for pair in m.start_values(instance.name, stage)):
        instance.call(f"setting {stage} {variable.name} = {value!r}", t,
                      lambda: instance.setter(variable.type)([variable.valueReference], [value]))
