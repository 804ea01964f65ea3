"""Figures of a sweep's cases.csv (PNG): each metric against each swept parameter, and their spread.

DIR/metrics_vs_<instance.parameter>.png: one panel per metric, one point per
case that ran to the end (failed cases are counted in the title);
DIR/metrics.png: the histogram of each metric over the cases.
"""
import pandas as pd
from matplotlib.figure import Figure

from qauv.cosim.studies.metrics import METRICS

_DPI = 110


def sweep_figures(cases_csv, spec, out):
    """Write the figures of the cases in `cases_csv` (a sweep of SweepSpec `spec`) into `out`; their paths."""
    cases = pd.read_csv(cases_csv)
    ok = cases[cases["status"] == "ok"]
    failed = len(cases) - len(ok)
    parameters = [name for name in spec.swept if name != spec.case_seed and name not in spec.linked]
    paths = [_panels(out / f"metrics_vs_{name}.png", f"{name}: {len(ok)} cases, {failed} failed",
                     lambda ax, metric, name=name: ax.plot(ok[name], ok[metric], "o", ms=3), name)
             for name in parameters]
    paths.append(_panels(out / "metrics.png", f"{len(ok)} cases, {failed} failed",
                         lambda ax, metric: ax.hist(ok[metric], bins=20), None))
    return paths


def _panels(path, title, draw, xlabel):
    rows = -(-len(METRICS) // 3)
    fig = Figure(figsize=(11, 3.25 * rows))
    fig.suptitle(title)
    for k, (metric, unit) in enumerate(METRICS.items()):
        ax = fig.add_subplot(rows, 3, k + 1)
        draw(ax, metric)
        label = f"{metric} ({unit})"
        ax.set(xlabel=xlabel or label, ylabel=label if xlabel else "cases")
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path
