"""The paper's closed loop as the default system of the generic commands (`qauv run`, `qauv export`; qauv.cli)."""
from contextlib import contextmanager

from qauv.cosim.commands.planning import DefaultSystem


def _system(ocean):
    """The paper's closed loop (qauv.studies.scenario.paper_system), with the ocean current's defaults if `ocean`."""
    from qauv.studies.scenario import paper_system

    return paper_system(ocean={} if ocean else None)


def _sensing(ocean, name):
    """The paper's closed loop with the sensing loop of suite `name` (qauv.sensors.SUITES)."""
    from qauv.errors import ConfigurationError
    from qauv.sensors import SUITES
    from qauv.studies.scenario import paper_system

    if name not in SUITES:
        raise ConfigurationError(f"--sensing {name!r}: no such suite (expected one of {', '.join(SUITES)})")
    return paper_system(ocean={} if ocean else None, sensing=dict(SUITES[name]))


@contextmanager
def _report(system_file):
    """qauv.studies.run.report.report, its figures drawn by a qauv.studies.figures.worker.FigureWorker: started now
    for the paper's system (before this process imports numpy: the import of run_report's modules waits for the
    run), and for a system file once its plan shows our plant (the figures need it), else not at all."""
    report = _Report(None if system_file is not None else _worker())
    try:
        yield report
    finally:
        if report.worker is not None:
            report.worker.close()


def _worker():
    from qauv.studies.figures.worker import FigureWorker

    return FigureWorker()


class _Report:
    """report(plan, outcome, out): qauv.studies.run.report.report; observe(plan): the observers of the run it
    reports on (run_report.Observations), so that the figures and the summary need no row kept in memory."""

    def __init__(self, worker):
        self.worker, self.observed = worker, None

    def observe(self, plan):
        from qauv.studies.run.report import Observations
        from qauv.studies.scenario import PLANT_INTERFACE, interface_mismatch

        if self.worker is None and interface_mismatch(plan, "plant", PLANT_INTERFACE, "the QAUV plant") is None:
            self.worker = _worker()
        self.observed = Observations(plan)
        return self.observed.factories()

    def __call__(self, plan, outcome, out):
        from qauv.studies.run.report import report as run_report

        run_report(plan, outcome, out, self.worker, self.observed)


def _clear(out):
    """qauv.studies.run.report.remove_figures."""
    from qauv.studies.run.report import remove_figures

    remove_figures(out)


#: The paper's closed loop (docs/model.md §6), its figures after `qauv run`.
PAPER = DefaultSystem("the paper's closed loop", _system, _report, _clear, _sensing)
