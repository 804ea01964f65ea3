"""The sensitivity study run (qauv.studies.paper.sensitivity): its sweeps on Dask, then DIR/sensitivity.md and
the figures DIR/figures/sensitivity_<name>.png from their cases.csv.

This module loads distributed, pandas and matplotlib: `qauv paper --validate` imports it only to run the study.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd
from matplotlib.figure import Figure

from qauv.cosim.engine.provenance import markdown, provenance
from qauv.studies.campaigns import WAIT_WORKERS
from qauv.studies.campaigns.cases_table import CASES_FILE
from qauv.studies.campaigns.sweep import run_sweep
from qauv.studies.campaigns.sweep_spec import SweepSpec, spec_fmus
from qauv.studies.figures.file import save_figure
from qauv.studies.paper.sensitivity import LABELS, STUDIES, TYPE, sensitivity_lines, study_specs
from qauv.studies.paper.validation import AXES, TABLE2

if TYPE_CHECKING:
    from qauv.studies.campaigns.cases_table import Tally
    from qauv.studies.paper.sensitivity import Setting


def run_sensitivity(out: Path, names: Sequence[str] | None = None, stop_time: float | None = None,
                    scheduler: str | None = None, workers: int | None = None,
                    progress: Callable[[float, str], object] | None = None, wait_workers: float = WAIT_WORKERS,
                    summary: Callable[[Tally], object] | None = None) -> list[Path]:
    """Run the studies `names` (default all) into out/<name>/ and write out/sensitivity.md and its figures.

    Parameters
    ----------
    out : path
        The output folder (a folder of the same studies is resumed).
    names : list of str, optional
        Studies of STUDIES to run.
    stop_time : float, optional
        Length of every run (s); default the specs' 600 s.
    scheduler, workers, progress, wait_workers, summary
        As for qauv.studies.campaigns.sweep.run_sweep.

    Returns
    -------
    list of Path
        sensitivity.md, then the figures.
    """
    tables, lengths = {}, set()
    for name in names or list(STUDIES):
        tables[name] = []
        for folder, spec in study_specs(name, stop_time):
            run_sweep(spec, out / name / folder, scheduler, workers, progress, wait_workers, summary)
            tables[name].append((spec, out / name / folder / CASES_FILE))
            lengths.add(spec.stop_time)
    facts = provenance(spec_fmus(spec for parts in tables.values() for spec, _ in parts))
    return write_sensitivity(out, {name: settings(parts) for name, parts in tables.items()}, sorted(lengths), facts)


def settings(parts: Sequence[tuple[SweepSpec, str | Path]]) -> list[Setting]:
    """[(label, {type: (x, y, z)})] of a study's sweeps [(SweepSpec, cases.csv)]: one entry per setting.

    A setting is one combination of the swept parameters other than the controller type (and the step of
    the sweep, when the study has several); its label names them. Settings with a failed case are left out.
    """
    rows = []
    for spec, path in parts:
        cases = pd.read_csv(path)
        keys = [n for n in spec.swept if n != TYPE and n not in spec.linked]
        step = [("step", spec.step)] if len(parts) > 1 else []
        for values, group in cases.groupby(keys, sort=False) if keys else [((), cases)]:
            values = values if isinstance(values, tuple) else (values,)
            if (group["status"] != "ok").any() or sorted(group[TYPE]) != [1, 2, 3]:
                continue
            label = ", ".join(f"{LABELS.get(n, n)} = {_value(n, v)}" for n, v in step + list(zip(keys, values)))  # pyright: ignore[reportArgumentType] (the groups' keys: numbers)
            errors = {int(r[TYPE]): tuple(float(r[f"max_abs_e_{a}"]) for a in AXES) for _, r in group.iterrows()}  # pyright: ignore[reportArgumentType] (a row's numbers)
            rows.append((label or "default", errors))
    return rows


def _value(name: str, value: float) -> str:
    if name == "plant.psi_init":
        return f"π/2 {'+' if value >= math.pi / 2 else '−'} {abs(value - math.pi / 2):.2g}"
    if name == "controller.type2_derivative":
        return "backward" if value == 1 else "dirty"
    return f"{value:g}"


def write_sensitivity(out: Path, studies: Mapping[str, Sequence[Setting]], lengths: list[float],
                      facts: Mapping[str, Any] | None = None) -> list[Path]:
    """out/sensitivity.md and out/figures/sensitivity_<study>.png from {study: settings(...)}; their paths.

    lengths: the stop times (s) of the runs, which the report states; facts: the provenance (cosim.engine.provenance)
    it opens with.
    """
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    paths = [sensitivity_figure(rows, figures / f"sensitivity_{name}.png", STUDIES[name])
             for name, rows in studies.items()]
    lines = ([markdown(facts).rstrip("\n"), ""] if facts else []) + sensitivity_lines(studies, lengths)
    path = out / "sensitivity.md"
    path.write_text("\n".join(lines) + "\n")
    return [path] + paths


def sensitivity_figure(rows: Sequence[Setting], path: Path, title: str) -> Path:
    """Each type's max |e_x|, |e_y|, |e_z| per setting, the paper's values dashed; `path`."""
    fig = Figure(figsize=(11, 3.6 + 0.12 * len(rows)))
    fig.suptitle(title)
    x = range(len(rows))
    for i, axis in enumerate(AXES):
        ax = fig.add_subplot(1, 3, i + 1)
        for k, color in zip(TABLE2, ("C0", "C1", "C2")):
            ax.plot(x, [e[k][i] for _, e in rows], "o-", color=color, ms=3, lw=1, label=f"Type {k}")
            ax.axhline(TABLE2[k][i], color=color, ls="--", lw=1)
        ax.set_xticks(list(x), [label for label, _ in rows], rotation=90, fontsize=7)
        ax.set(ylabel=f"max |{axis}_e| (m)", title=f"{axis}: ours (points), paper (dashed)")
        ax.grid(True, lw=0.3)
    fig.axes[0].legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, 110)
