"""qauv.cosim's command line on its own (the generic commands, no default system) and with a default system that is
not the paper's: the generic `run` takes its system from its caller (docs/python-api.md)."""
import json
from contextlib import nullcontext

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


def test_run_takes_the_default_system_its_caller_gives(plant_fmu, tmp_path, capsys):
    """A plant alone at z = 5 m, neutral and at rest, as the default: it stays there, and run.json names it."""
    reports = []

    def system(ocean):
        return System([Component("vehicle", plant_fmu, {"z_init": 5.0})], stop_time=1.0, step=0.01)

    def report(system_file):  # prepared before the run: what it gives draws after it
        reports.append(("prepared", system_file))
        return nullcontext(lambda plan, outcome, out: reports.append(out))

    default = DefaultSystem("one resting plant", system, report=report)
    assert cli.main(["run", "--out", str(tmp_path)], default_system=default) == 0
    result = read_result(tmp_path / "result.csv")
    assert result.time[-1] == 1.0 and np.all(result["vehicle.z"] == 5.0)
    assert json.loads((tmp_path / "run.json").read_text())["system"] == "one resting plant"
    assert reports == [("prepared", None), tmp_path], "the default's report is prepared once and draws once, after " \
                                                       "the run"
