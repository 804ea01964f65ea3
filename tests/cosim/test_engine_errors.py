"""The master's C stepping loop and error paths (cosim/engine/stepper.c, master.py, instance.py, results.py):
the GIL around foreign FMUs, statuses of Python operations, and errors that must not hide one another."""
import ctypes
import json
from ctypes import addressof, c_void_p, cast

import pandas
import pytest
from c_fmus import build_c_fmu
from fmpy import extract

from qauv.cosim.engine import _stepper, result_writers
from qauv.cosim.engine.instance import Instance, runs_python
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.result_writers import ResultWriter
from qauv.cosim.engine.stepping import PYTHON, STEP, Op
from qauv.cosim.engine.system import Component, System
from qauv.errors import SimulationError

#: A C function in the place of an FMU's fmi2DoStep: PyGILState_Check takes no arguments (the four passed are
#: ignored under the x86-64 System V calling convention) and returns 1, which the loop reads as fmi2Warning,
#: exactly when the calling thread holds the GIL.
GIL_HELD = cast(ctypes.pythonapi.PyGILState_Check, c_void_p).value


def run_ops(ops, callables=(), steps=3):
    """_stepper.run over `steps` steps of the operations (no buffer rows): (step, operation, status, exception)."""
    array = (Op * len(ops))(*ops)
    return _stepper.run(addressof(array), len(ops), 0.0, 0.01, 0, 0, steps, 0, 0, 0, tuple(callables), 0)


def test_a_foreign_fmu_is_called_without_the_gil_for_a_chunk_of_foreign_fmus_only():
    assert run_ops([Op(STEP, 0, GIL_HELD, None, gil=0)] * 2) == (3, 0, 0, None)


def test_a_foreign_fmu_beside_python_operations_is_called_without_the_gil():
    ops = [Op(PYTHON, 0, index=0), Op(STEP, 0, GIL_HELD, None, gil=0)]
    assert run_ops(ops, [lambda row, t: None]) == (3, 0, 0, None)


def test_a_python_fmu_is_called_with_the_gil_held():
    ops = [Op(STEP, 0, GIL_HELD, None, gil=0), Op(STEP, 0, GIL_HELD, None, gil=1)]
    assert run_ops(ops) == (0, 1, 1, None)  # the second operation saw the GIL held: "fmi2Warning"


def test_the_status_a_python_operation_returns_stops_the_loop_there():
    assert run_ops([Op(PYTHON, 0, index=0)], [lambda row, t: 3 if row == 2 else None]) == (1, 0, 3, None)


@pytest.mark.parametrize("result", ["ok", 1.5, [0]])
def test_a_python_operation_returning_no_status_is_a_type_error_naming_it(result):
    step, operation, status, error = run_ops([Op(PYTHON, 0, index=0)], [lambda row, t: result])
    assert (step, operation, status) == (0, 0, -1)
    assert isinstance(error, TypeError) and repr(result) in str(error), error


def test_our_fmus_run_python_and_a_c_fmu_does_not(plant_dir, tmp_path):
    signals = extract(str(build_c_fmu("signals", tmp_path)), unzipdir=tmp_path / "signals")
    assert runs_python(plant_dir, "QAUVPlant") and not runs_python(signals, "signals")


def signals_plan(tmp_path, parameters):
    fmu = build_c_fmu("signals", tmp_path)
    return make_plan(System([Component("s", fmu, parameters)], [], stop_time=0.5, step=0.05))


def test_a_python_exception_in_a_call_is_reported_as_itself_not_as_the_fmus_last_message(tmp_path):
    plan = signals_plan(tmp_path, {})
    instance = Instance(plan.instances[0], extract(str(plan.instances[0].fmu), unzipdir=tmp_path / "unzipped"))
    try:
        instance.log.append((3, "an older message of the FMU"))

        def broken():
            raise TypeError("a wrong argument")

        with pytest.raises(SimulationError, match="TypeError: a wrong argument") as raised:
            instance.call("fmi2SetupExperiment", 0.0, broken)
        assert "older message" not in str(raised.value)
    finally:
        instance.free(terminate=False)


def test_a_pipe_size_the_system_refuses_leaves_the_default_pipe(tmp_path, monkeypatch):
    real = result_writers.fcntl.fcntl

    def refusing(fd, command, *args):
        if command == getattr(result_writers.fcntl, "F_SETPIPE_SZ", 1031):
            raise PermissionError(1, "Operation not permitted")
        return real(fd, command, *args)

    monkeypatch.setattr(result_writers.fcntl, "fcntl", refusing)
    writer = ResultWriter(tmp_path / "result.csv", ["time", "x"], "rr")
    writer.write([[0.0, 1.5], [0.1, -2.0]])
    writer.close()
    assert pandas.read_csv(tmp_path / "result.csv").values.tolist() == [[0.0, 1.5], [0.1, -2.0]]


def test_a_writer_failing_at_close_does_not_hide_the_error_that_stopped_the_run(tmp_path, monkeypatch):
    plan = signals_plan(tmp_path, {"discard_at": 0.2})

    def failing_close(self):
        raise OSError("writing result.csv failed: disk full")

    monkeypatch.setattr(ResultWriter, "close", failing_close)
    with pytest.raises(SimulationError, match="discard_at"):
        Master(plan).run(tmp_path / "out" / "result.csv")
    ended = json.loads((tmp_path / "out" / "run.json").read_text())["ended"]
    assert "discard_at" in ended and "disk full" in ended, ended


def test_a_stepping_extension_built_from_another_stepper_c_is_refused_before_it_is_called():
    import types

    from qauv.cosim.engine import stepping
    from qauv.errors import BuildError

    stepping.check_stepper()  # the installed extension: its layout is the master's
    real = stepping._stepper.OP_LAYOUT
    assert real[0] == ctypes.sizeof(Op) and len(real) == 1 + len(Op._fields_)
    moved = (real[0] + 8, *real[1:])  # a field added at the end
    kinds = stepping._stepper.OP_KINDS
    assert kinds == (stepping.TRANSFER, stepping.STEP, stepping.PYTHON, stepping.TRANSFER3, stepping.BOOLEANS3,
                     stepping.STEP3, stepping.INTEGRATE, stepping.STOPPED, stepping.HANDOVER)
    renumbered = (*kinds[:-2], -4, kinds[-1])  # another status for a stopped run
    integrator = stepping._stepper.INTEGRATOR_LAYOUT
    assert integrator[0][0] == ctypes.sizeof(stepping.Integrator)
    shifted = ((integrator[0][0], *integrator[0][1:-1], integrator[0][-1] + 8), integrator[1])  # a field moved
    reasons = (integrator[0], (1, 0, *integrator[1][2:]))  # the reasons for a hand-over renumbered
    for layout, kind, solver in ((None, kinds, integrator), (moved, kinds, integrator), (real[:-1], kinds, integrator),
                                 (real, None, integrator), (real, renumbered, integrator), (real, kinds, None),
                                 (real, kinds, shifted), (real, kinds, reasons)):
        stale = types.SimpleNamespace(__name__="qauv.cosim.engine._stepper", __file__="_stepper.so")
        for name, value in (("OP_LAYOUT", layout), ("OP_KINDS", kind), ("INTEGRATOR_LAYOUT", solver)):
            if value is not None:
                setattr(stale, name, value)
        with pytest.raises(BuildError, match=r"^qauv\.cosim\.engine\._stepper \(_stepper\.so\) was built from another "
                                             r"cosim/engine/stepper\.c: .*reinstall qauv"):
            stepping.check_stepper(stale)


def test_a_stepping_extension_older_than_its_source_is_refused(tmp_path):
    """In a source tree, stepper.c edited after the extension was built: one line asking for the rebuild."""
    import os
    import types

    from qauv.cosim.engine import stepping
    from qauv.errors import BuildError

    built, source = tmp_path / "_stepper.so", tmp_path / "stepper.c"
    built.write_bytes(b"")
    source.write_text("/* the loop */\n")
    extension = types.SimpleNamespace(__name__="qauv.cosim.engine._stepper", __file__=str(built),
                                      OP_LAYOUT=stepping._stepper.OP_LAYOUT, OP_KINDS=stepping._stepper.OP_KINDS,
                                      INTEGRATOR_LAYOUT=stepping._stepper.INTEGRATOR_LAYOUT)
    os.utime(source, ns=(1_000_000_000, 1_000_000_000))
    os.utime(built, ns=(2_000_000_000, 2_000_000_000))
    stepping.check_stepper(extension, source)  # built after its source: fine
    stepping.check_stepper(extension, tmp_path / "absent.c")  # an installed copy has no source: fine
    os.utime(source, ns=(3_000_000_000, 3_000_000_000))
    with pytest.raises(BuildError, match=r"\(.*_stepper\.so\) is older than .*stepper\.c, which has changed since it "
                                         r"was built; reinstall qauv"):
        stepping.check_stepper(extension, source)
