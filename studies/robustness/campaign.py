"""The robustness study run (qauv.studies.robustness.study): the checked studies' sweeps on one Dask cluster, then
DIR/robustness.md (qauv.studies.robustness.report). Each study's figures are drawn, one task each, in processes
of their own (FIGURE_PROCESSES, started fresh: this process runs Dask's threads) while the cluster runs the next
study's cases, so that the workers do not wait for them and the machine's cores share both.

This module loads distributed and pandas: `qauv robustness` imports it only to run the studies.
"""
from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Mapping
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from qauv.studies.campaigns import WAIT_WORKERS
from qauv.studies.campaigns.cases_table import CASES_FILE
from qauv.studies.campaigns.cluster import cluster_address
from qauv.studies.campaigns.sweep import run_sweep
from qauv.studies.campaigns.sweep_figures import figure_parameters, sweep_figure
from qauv.studies.robustness.report import write_report
from qauv.studies.robustness.study import STUDIES

if TYPE_CHECKING:
    from qauv.studies.campaigns.cases_table import Tally
    from qauv.studies.campaigns.sweep_spec import SweepSpec


#: Processes drawing the studies' figures (matplotlib, about a second to start each).
FIGURE_PROCESSES = 2


def run_robustness(specs: Mapping[str, SweepSpec], out: Path, scheduler: str | None = None, workers: int | None = None,
                   progress: Callable[[float, str], object] | None = None, wait_workers: float = WAIT_WORKERS,
                   summary: Callable[[Tally], object] | None = None, case_timeout: float | None = None) -> list[Path]:
    """Run the checked studies {name: SweepSpec} into out/<name>/ and write out/robustness.md; the paths.

    The cluster arguments, `progress`, `summary` and `case_timeout` are run_sweep's; every study runs on one cluster
    (cluster.cluster_address); a study with cases not run stops the study there (CasesNotRun), before the report.
    """
    paths, tables, drawn = [], {}, []
    drawing = ProcessPoolExecutor(FIGURE_PROCESSES, mp_context=multiprocessing.get_context("spawn"))
    with cluster_address(scheduler, workers) as address, drawing:
        for name, spec in specs.items():
            paths += run_sweep(spec, out / name, address, None, progress, wait_workers, summary,
                               figures=False, case_timeout=case_timeout)
            tables[name] = pd.read_csv(out / name / CASES_FILE)
            drawn += [drawing.submit(sweep_figure, out / name / CASES_FILE, spec, out / name, parameter)
                      for parameter in figure_parameters(spec)]
        paths += [figure.result() for figure in drawn]
    return paths + [write_report(out / "robustness.md", specs, tables, STUDIES)]
