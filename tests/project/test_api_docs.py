"""The public API is documented in numpydoc style: every public function names each of its parameters."""
import importlib
import inspect
import re

import pytest

#: Modules whose public functions carry numpydoc Parameters sections.
MODULES = ["qauv.cosim.formats.loading", "qauv.cosim.formats.ssp", "qauv.cosim.formats.osp",
           "qauv.cosim.formats.container", "qauv.cosim.formats.system_file", "qauv.studies.analysis.linear_report",
           "qauv.cosim.engine.settings", "qauv.studies.run.report", "qauv.cosim.cli", "qauv.cli",
           "qauv.fmus.packaging.build",
           "qauv.cosim.engine.master", "qauv.cosim.engine.stepping", "qauv.cosim.engine.exchange_layout",
           "qauv.cosim.engine.results", "qauv.cosim.engine.linearize_fmu",
           "qauv.cosim.formats.libcosim", "qauv.cosim.engine.names", "qauv.cosim.commands.output",
           "qauv.cosim.commands.planning", "qauv.studies.run.default_system",
           "qauv.studies.league.contest", "qauv.studies.league.report",
           "qauv.plant.linear", "qauv.plant.analysis", "qauv.plant.limit",
           "qauv.cosim.engine.realtime", "qauv.fmus.controller_peer", "qauv.fmus.slaves.wire", "qauv.api"]


def public_functions(name):
    module = importlib.import_module(name)
    return [(f"{name}.{n}", f) for n, f in vars(module).items()
            if inspect.isfunction(f) and not n.startswith("_") and f.__module__ == name]


FUNCTIONS = [entry for name in MODULES for entry in public_functions(name)]


@pytest.mark.parametrize("name, function", FUNCTIONS, ids=[n for n, _ in FUNCTIONS])
def test_docstring_names_each_parameter(name, function):
    doc = inspect.getdoc(function)
    assert doc, f"{name} has no docstring"
    parameters = [p for p in inspect.signature(function).parameters if p not in ("self", "cls")]
    if parameters:
        assert re.search(r"^Parameters\n-{10}$", doc, re.M), f"{name}: no numpydoc Parameters section"
    missing = [p for p in parameters if not re.search(rf"^(\*\*?)?{p}( :|,|$)|^[\w, ]*\b{p}\b[\w, ]* :", doc, re.M)]
    assert not missing, f"{name}: parameters {missing} are not described"
