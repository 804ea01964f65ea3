"""Figures of a sweep's cases.csv (PNG): each metric against each swept parameter, and their spread.

DIR/metrics_vs_<instance.parameter>.png: one panel per metric, one point per
case that ran to the end (failed cases are counted in the title);
DIR/metrics.png: the histogram of each metric over the cases. Axes carry
the units the FMUs declare for the swept parameters; count axes have integer
ticks.
"""
from __future__ import annotations

from collections.abc import Callable, Iterable
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import unit_of
from qauv.studies.campaigns.sweep_spec import base_system
from qauv.studies.figures.file import save_figure
from qauv.studies.metrics import METRICS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from qauv.studies.campaigns.sweep_spec import SweepSpec

_DPI = 110


def sweep_figures(cases_csv: str | PathLike[str], spec: SweepSpec, out: Path) -> list[Path]:
    """Write the figures of the cases in `cases_csv` (a sweep of SweepSpec `spec`) into `out`; their paths."""
    return [sweep_figure(cases_csv, spec, out, name) for name in figure_parameters(spec)]


def figure_parameters(spec: SweepSpec) -> list[str | None]:
    """What each figure of a sweep shows: a swept parameter (its own, not the seed or a linked one), then None for
    the histograms."""
    return [name for name in spec.swept if name != spec.case_seed and name not in spec.linked] + [None]


def sweep_figure(cases_csv: str | PathLike[str], spec: SweepSpec, out: Path, parameter: str | None) -> Path:
    """out/metrics_vs_<parameter>.png of the cases in `cases_csv`, or out/metrics.png (their histograms) for None;
    its path."""
    cases = pd.read_csv(cases_csv)
    ok = cases[cases["status"] == "ok"]
    failed = len(cases) - len(ok)
    if parameter is None:
        return _panels(out / "metrics.png", f"{len(ok)} cases, {failed} failed",
                       lambda ax, metric: ax.hist(ok[metric], bins=20), None)
    return _panels(out / f"metrics_vs_{parameter}.png", f"{parameter}: {len(ok)} cases, {failed} failed",
                   lambda ax, metric: ax.plot(ok[parameter], ok[metric], "o", ms=3),
                   parameter_labels(spec, [parameter])[parameter])


def parameter_labels(spec: SweepSpec, names: Iterable[str]) -> dict[str, str]:
    """{"instance.parameter": axis label with the unit its FMU declares, e.g. "plant.F_max (N)"}."""
    plan = make_plan(base_system(spec))
    labels = {}
    for name in names:
        instance, _, variable = name.partition(".")
        unit = unit_of(plan.instance(instance).variables[variable])
        labels[name] = f"{name} ({unit})" if unit else name
    return labels


def _panels(path: Path, title: str, draw: Callable[[Axes, str], object], xlabel: str | None) -> Path:
    return save_figure(metrics_figure(title, draw, xlabel), path, _DPI)


def metrics_figure(title: str, draw: Callable[[Axes, str], object], xlabel: str | None) -> Figure:
    """One panel per metric: draw(ax, metric) against `xlabel`, or a histogram of cases when xlabel is None."""
    rows = -(-len(METRICS) // 3)
    fig = Figure(figsize=(11, 3.25 * rows))
    fig.suptitle(title)
    for k, (metric, unit) in enumerate(METRICS.items()):
        ax = fig.add_subplot(rows, 3, k + 1)
        draw(ax, metric)
        label = f"{metric} ({unit})"
        ax.set(xlabel=xlabel or label, ylabel=label if xlabel else "cases")
        if not xlabel:
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    return fig
