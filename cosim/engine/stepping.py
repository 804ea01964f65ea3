"""The master's stepping program: the calls of one communication step as operations of the C loop
(cosim/engine/stepper.c, the extension qauv.cosim.engine._stepper), and how each call's status is judged.

The loop runs a chunk of steps through the operations and hands back the first
status that is not fmi2OK; `Program.check` judges it. The extension is checked
at import against this module's copies of its operation layout and kinds, and in
a source tree against the age of stepper.c.
"""
from __future__ import annotations

from ctypes import Structure, addressof, c_double, c_int32, c_size_t, c_ssize_t, c_void_p, cast, sizeof
from pathlib import Path

from qauv.errors import BuildError

from . import _stepper  # pyright: ignore[reportAttributeAccessIssue]  (a C extension, no stub)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Sequence
    from types import ModuleType

    from qauv.cosim.engine.exchange_layout import Phase


class Op(Structure):
    """One operation of the C stepping loop: the layout of qauv_op in cosim/engine/stepper.c."""
    _fields_ = [("kind", c_int32), ("late", c_int32), ("function", c_void_p), ("component", c_void_p),
                ("vrs", c_void_p), ("n", c_size_t), ("offset", c_ssize_t), ("index", c_ssize_t), ("gil", c_int32),
                ("terminate", c_int32), ("early", c_int32), ("status", c_int32), ("last_time", c_double)]


class Integrator(Structure):
    """A Model Exchange FMU under the C loop's fixed-step solver (the INTEGRATE operation): the layout of
    qauv_integrator in cosim/engine/stepper.c; cosim/engine/model_exchange.py fills it."""
    _fields_ = [("version", c_int32), ("euler", c_int32), ("step", c_double), ("next_event", c_double),
                ("component", c_void_p), ("set_time", c_void_p), ("set_states", c_void_p), ("get_states", c_void_p),
                ("get_derivatives", c_void_p), ("completed", c_void_p), ("nx", c_size_t), ("work", c_void_p),
                ("handover", c_int32), ("call", c_int32), ("time", c_double), ("end", c_double)]


#: The kinds of operation, as stepper.c numbers them.
TRANSFER, STEP, PYTHON, TRANSFER3, BOOLEANS3, STEP3, INTEGRATE = 0, 1, 2, 3, 4, 5, 6
#: The status with which stepper.c stops at an fmi3DoStep that ended the run or returned early.
STOPPED = -2
#: The status with which INTEGRATE hands the step (or its rest) to the Python solver, and why (Integrator.handover).
HANDOVER = -3
TIME_EVENT, STEP_EVENT, TERMINATE = 0, 1, 2
#: The FMI 2.0 calls of INTEGRATE in the order of its numbers for them (Integrator.call names the one that failed).
INTEGRATOR_CALLS = ("fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetContinuousStates", "fmi2GetDerivatives",
                    "fmi2CompletedIntegratorStep")
#: The repository this module is in when it runs from a source tree (an editable install), else None: an installed
#: copy's files carry the times of their unpacking, which say nothing of which was built from which.
_TREE = Path(__file__).resolve().parents[2]
#: stepper.c of that source tree, which the extension must not be older than.
SOURCE = _TREE / "cosim" / "engine" / "stepper.c" if (_TREE / "pyproject.toml").is_file() else None


def check_stepper(stepper: ModuleType = _stepper, source: Path | None = SOURCE) -> None:
    """Refuse a stepping extension built from another cosim/engine/stepper.c than this master's.

    Parameters
    ----------
    stepper : module
        The extension (qauv.cosim.engine._stepper).
    source : pathlib.Path, optional
        stepper.c of the source tree this runs from: the extension must not be older (None: an installed copy).

    Raises
    ------
    qauv.errors.BuildError
        Its OP_LAYOUT (the size and field offsets of its qauv_op), OP_KINDS (the numbers of its kinds of
        operation, of STOPPED and HANDOVER) or INTEGRATOR_LAYOUT (its qauv_integrator's, and the numbers of its
        reasons and calls) is missing or not this module's: calling it would read the operations wrongly (a
        crash, or wrong numbers); or `source` has changed since the extension was built. It must be rebuilt.
    """
    name, built_file = stepper.__name__, getattr(stepper, "__file__", None)
    kinds = (TRANSFER, STEP, PYTHON, TRANSFER3, BOOLEANS3, STEP3, INTEGRATE, STOPPED, HANDOVER)
    integrator = (_layout(Integrator), (TIME_EVENT, STEP_EVENT, TERMINATE, *range(len(INTEGRATOR_CALLS))))
    for what, built, expected in (("operation layout", getattr(stepper, "OP_LAYOUT", None), _layout(Op)),
                                  ("kinds of operation", getattr(stepper, "OP_KINDS", None), kinds),
                                  ("integrator", getattr(stepper, "INTEGRATOR_LAYOUT", None), integrator)):
        if built != expected:
            raise BuildError(f"{name} ({built_file or 'built in'}) was built from another cosim/engine/stepper.c: "
                             f"its {what} {built} is not {expected}; reinstall qauv (pip install .) to rebuild it")
    changed = built_file and source is not None and source.is_file() and \
        source.stat().st_mtime_ns > Path(built_file).stat().st_mtime_ns
    if changed:
        raise BuildError(f"{name} ({built_file}) is older than {source}, which has changed since it was built; "
                         "reinstall qauv (pip install -e .) to rebuild it")


def _layout(structure: type[Structure]) -> tuple[int, ...]:
    """A ctypes structure's size and its fields' offsets, as stepper.c reports its C structures'."""
    return (sizeof(structure), *(getattr(structure, field[0]).offset for field in structure._fields_))


check_stepper()


class Program:
    """The calls of one communication step as C operations, in order, and how to judge each one's status.

    Per phase: its input transfers (at t), its String inputs, its fmi2DoStep
    calls (a Model Exchange FMU's integration where it has an Integrator), its
    output transfers (at t + h), its String outputs. With `timed`, the C loop
    adds each call's duration to a per-operation total.
    """

    def __init__(self, phases: Sequence[Phase], timed: bool) -> None:
        self.phases = phases
        self._calls, self.checks, ops = [], [], []
        for phase in phases:
            ops += self._transfers(phase.sets, phase.string_sets, late=0)
            for f, c, instance in phase.steps:
                if instance.integrator is not None:
                    ops.append(Op(INTEGRATE, 0, None, addressof(instance.integrator), gil=instance.runs_python))
                else:
                    kind = STEP3 if instance.fmi_version == 3 else STEP
                    ops.append(Op(kind, 0, cast(f, c_void_p).value, c, gil=instance.runs_python))
                self.checks.append((instance, "step", None))
            ops += self._transfers(phase.reads, phase.string_reads, late=1)
        self.ops = (Op * len(ops))(*ops)
        self.callables = tuple(self._calls)
        self.seconds = (c_double * len(ops))() if timed else None

    def _transfers(self, transfers, string_transfers, late):
        """The operations of raw transfers, then of String transfers (Python callables); late: at t + h."""
        ops = []
        for t in transfers:
            kind = TRANSFER if t.instance.fmi_version == 2 else BOOLEANS3 if t.kind == "boolean" else TRANSFER3
            ops.append(Op(kind, late, cast(t.function, c_void_p).value, t.component, t.vrs, t.n, t.offset,
                           gil=t.instance.runs_python))
            self.checks.append((t.instance, t.direction, t.what))
        for f in string_transfers:
            ops.append(Op(PYTHON, late, index=len(self._calls)))
            self._calls.append(f)
            self.checks.append((None, None, None))
        return ops

    def run(self, t0: float, h: float, first: int, start: int, stop: int, start_op: int, row0: int,
            stride: int) -> tuple[int, int, int, BaseException | None]:
        """The C loop over steps start..stop-1 of the chunk that begins at step `first` (row address row0), from
        operation start_op; (step, operation, status, exception) where it stopped (stepper.c's run)."""
        return _stepper.run(addressof(self.ops), len(self.ops), t0, h, first, start, stop, start_op, row0, stride,
                            self.callables, 0 if self.seconds is None else addressof(self.seconds))

    def check(self, j: int, status: int, t: float, h: float) -> None:
        """Judge status of operation j at the step from t (s): return on a warning, else raise."""
        instance, kind, what = self.checks[j]
        op = self.ops[j]
        if kind == "step" and op.kind == STEP3:
            instance.check_step(op.status if status == STOPPED else status, t,
                                (op.terminate, op.early, op.last_time))
        elif kind == "step":
            instance.check_step(status, t)
        else:
            instance.check(status, what, t + h if self.ops[j].late else t)

    def timings(self) -> dict[tuple[str, str], float] | None:
        """{(instance, 'get' | 'set' | 'step'): seconds in those calls}, or None when not timed."""
        if self.seconds is None:
            return None
        totals = {}
        for (instance, kind, _), seconds in zip(self.checks, self.seconds):
            if instance is not None:
                totals[instance.name, kind] = totals.get((instance.name, kind), 0.0) + seconds
        return totals
