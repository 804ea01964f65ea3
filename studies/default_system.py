"""The paper's closed loop as the default system of the generic commands (`qauv run`, `qauv export`; qauv.cli)."""
from qauv.cosim.commands.planning import DefaultSystem


def _system(ocean):
    """The paper's closed loop (qauv.studies.scenario.paper_system), with the ocean current's defaults if `ocean`."""
    from qauv.studies.scenario import paper_system

    return paper_system(ocean={} if ocean else None)


def _report(plan, outcome, out):
    """qauv.studies.run_report.report: the figures and the summary line."""
    from qauv.studies.run_report import report

    report(plan, outcome, out)


def _clear(out):
    """qauv.studies.run_report.remove_figures."""
    from qauv.studies.run_report import remove_figures

    remove_figures(out)


#: The paper's closed loop (docs/model.md §6), its figures after `qauv run`.
PAPER = DefaultSystem("the paper's closed loop", _system, _report, _clear, ("qauv.studies.plots",))
