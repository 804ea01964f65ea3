"""What `qauv run` writes beside result.csv and run.json for this package: the report (the figures and the tracking
summary, qauv.studies.run.report), run.mcap (--mcap) and the animation (--animate).

Light to import: the figure worker is started before this process imports numpy, the modules that draw and
record (qauv.studies.run.report) when the command enters the outputs.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qauv.cosim.commands.planning import RunOutputs
from qauv.studies.figures.worker import FigureWorker
from qauv.studies.scenario import PLANT_INTERFACE, interface_mismatch

if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path

    from qauv.cosim.engine.master import Run
    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.row_sinks import RowWriter, RunColumns
    from qauv.studies.run.report import PaperReport


class PaperOutputs(RunOutputs):
    """The outputs of `qauv run` (qauv.cosim.commands.planning.RunOutputs) for a run of the paper's system or of a
    system file.

    The figure worker (qauv.studies.figures.worker) starts when the command enters this, for the paper's system,
    and for a system file once its plan shows our plant (the figures need it), else not at all; what draws and
    records (qauv.studies.run.report.PaperReport) is imported once entered, after the worker has started.

    Parameters
    ----------
    system_file : pathlib.Path or None
        The command's SYSTEM; None for the paper's closed loop.
    chosen : dict
        The outputs asked for (qauv.studies.commands.run.options): mcap, mcap_rate (Hz or None), animate,
        animate_speed (simulated s per s of film), animate_fps (frames per s).
    """

    #: What draws and records, from __enter__ on.
    report: PaperReport

    def __init__(self, system_file: Path | None, chosen: dict[str, Any]) -> None:
        self.system_file, self.chosen = system_file, chosen
        self.worker: FigureWorker | None = None

    def __enter__(self) -> PaperOutputs:
        if self.system_file is None:
            self.worker = _worker()
        from qauv.studies.run.report import PaperReport  # inside: numpy, once the figure worker has started

        self.report = PaperReport(self.chosen)
        return self

    def __exit__(self, *exc: object) -> None:
        if self.worker is not None:
            self.worker.close()

    def clear(self, out: Path) -> None:
        """Remove the figures an earlier run drew into `out` (PaperReport.clear)."""
        self.report.clear(out)

    def observers(self, plan: Plan, out: Path) -> list[Callable[[RunColumns], RowWriter]]:
        """The observers of PaperReport; for a system file whose plan shows our plant, the figure worker started."""
        observers = self.report.observers(plan, out)
        if self.worker is None and interface_mismatch(plan, "plant", PLANT_INTERFACE, "the QAUV plant") is None:
            self.worker = _worker()
        return observers

    def after(self, plan: Plan, outcome: Run, out: Path) -> None:
        """The figures and the summary line, then the animation (PaperReport.after)."""
        self.report.after(plan, outcome, out, self.worker)


def _worker() -> FigureWorker:
    """A new figure worker (a process importing matplotlib while the run goes)."""
    return FigureWorker()
