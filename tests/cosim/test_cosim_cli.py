"""qauv.cosim's command line on its own (the generic commands, no default system) and with a default system that is
not the paper's: the generic `run` takes its system from its caller (docs/python-api.md)."""
import json

import numpy as np

from qauv.cosim import cli
from qauv.cosim.commands.planning import DefaultSystem
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component, System


def test_alone_it_has_the_generic_commands_only():
    names = set(cli.parser()._subparsers._group_actions[0].choices)  # type: ignore[union-attr]
    assert names == {"build", "run", "export"}


def test_run_without_a_system_and_without_a_default_is_refused_in_one_line(tmp_path, capsys):
    assert cli.main(["run", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("qauv run: no SYSTEM given") and "system file" in err[0]
    assert not (tmp_path / "out").exists()


OWN_RUN = """
from qauv.cosim.commands import run as generic
from qauv.cosim.commands.run import RunOutputs

add_arguments = generic.add_arguments
EVENTS = []


class Logged(RunOutputs):
    def __enter__(self):
        EVENTS.append("entered")
        return self

    def __exit__(self, *exc):
        EVENTS.append("left")

    def clear(self, out):
        EVENTS.append(("clear", out))

    def observers(self, plan, out):
        class Counter:
            def __init__(self, columns):
                self.rows, self.names = 0, columns.names

            def write(self, rows, strings):
                self.rows += len(rows)

            def close(self):
                EVENTS.append(("rows", self.rows, self.names[:2]))
        return [Counter]

    def after(self, plan, outcome, out):
        EVENTS.append(("after", outcome.rows, out))


def run(args):
    args.outputs = Logged()
    return generic.run(args)
"""


def test_run_takes_the_default_system_and_the_outputs_its_caller_gives(plant_fmu, tmp_path, monkeypatch):
    """A plant alone at z = 5 m, neutral and at rest, as the default: it stays there, and run.json names it; an
    application's `run` command gives the outputs (RunOutputs): entered before the run, its folder cleared, its
    observer sees every row, after() once the run is written, left at the end, each once and in that order."""
    (tmp_path / "own_run.py").write_text(OWN_RUN)
    monkeypatch.syspath_prepend(str(tmp_path))
    import own_run  # type: ignore[import-not-found]

    def system(ocean):
        return System([Component("vehicle", plant_fmu, {"z_init": 5.0})], stop_time=1.0, step=0.01)

    default = DefaultSystem("one resting plant", system)
    out = tmp_path / "out"
    commands = {"run": ("own_run", "run, with outputs of its own")}
    assert cli.main(["run", "--out", str(out)], commands=commands, default_system=default) == 0
    result = read_result(out / "result.csv")
    assert result.time[-1] == 1.0 and np.all(result["vehicle.z"] == 5.0)
    assert json.loads((out / "run.json").read_text())["system"] == "one resting plant"
    assert own_run.EVENTS == ["entered", ("clear", out), ("rows", 101, ["time", "vehicle.x"]), ("after", 101, out),
                              "left"]
