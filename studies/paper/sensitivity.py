"""Sensitivity of Table 2 to what the paper leaves unstated, as sweep campaigns on the paper's scenario.

Studies (sweep specs in studies/paper/validation_specs/<name>.toml, each with
the three controller types in its grid): heading (psi_init), position
(x_init, y_init), surge (u_init), kappa (the four filter time constants
together, [linked]), type2 (Type 2's backward difference or dirty derivative,
kappa_d), step (the communication step: the spec's extra key `steps` makes one
sweep per value) and combined (the choices together). Each sweep runs into
DIR/<name>/ (DIR/step/h_<step>/ for the steps); DIR/sensitivity.md has per
study and setting the three types' max |e_x|, |e_y|, |e_z|, whether the
paper's ordering holds and the distance to Table 2 (the largest relative
difference over its nine numbers), the setting closest to Table 2 beside it,
and the figures DIR/figures/sensitivity_<name>.png.
"""
import math
from importlib.resources import files

from qauv.cosim.engine.provenance import markdown, provenance
from qauv.errors import ConfigurationError
from qauv.studies.campaigns.cluster import WAIT_WORKERS
from qauv.studies.campaigns.sweep_spec import parse_spec, spec_fmus, tomllib
from qauv.studies.figures.file import save_figure
from qauv.studies.paper.validation import AXES, ORDER, TABLE2, ordering_holds, run_length, table2_distance, table2_rows

#: Study name -> what it varies (the report's headings).
STUDIES = {"heading": "Initial heading psi_init", "position": "Initial position x_init, y_init",
           "surge": "Initial surge speed u_init", "kappa": "Filter time constants κ (all four together)",
           "type2": "Type 2's derivative of the virtual control", "step": "Communication step h",
           "combined": "The unstated choices together"}
TYPE = "controller.controller_type"
STEPS = "steps"  # the validation specs' extra key: one sweep per communication step
#: --quick: every run this long (s).
QUICK_STOP = 20.0
#: Setting labels: parameter -> short name.
LABELS = {"plant.psi_init": "ψ0", "plant.x_init": "x0", "plant.y_init": "y0", "plant.u_init": "u0",
          "controller.kappa_u": "κ", "controller.type2_derivative": "T2 derivative", "controller.kappa_d": "κ_d",
          "step": "h"}


def study_specs(name, stop_time=None):
    """[(sub-folder, SweepSpec)] of study `name`: one sweep, or one per communication step.

    Parameters
    ----------
    name : str
        One of STUDIES.
    stop_time : float, optional
        Replaces every run's stop time (t_steady at most half of it).

    Returns
    -------
    list of (str, SweepSpec)
    """
    if name not in STUDIES:
        raise ConfigurationError(f"study {name!r}: expected one of {', '.join(STUDIES)}")
    data = tomllib.loads((files("qauv.studies.paper") / "validation_specs" / f"{name}.toml").read_text())
    steps = data.pop(STEPS, None)
    variants = [("", data)] if steps is None else [(f"h_{h:g}", {**data, "step": h}) for h in steps]
    specs = []
    for folder, variant in variants:
        spec = parse_spec(variant)
        if stop_time is not None:
            spec.stop_time, spec.t_steady = stop_time, min(spec.t_steady, stop_time / 2)
        specs.append((folder, spec))
    return specs


def run_sensitivity(out, names=None, stop_time=None, scheduler=None, workers=None, progress=None,
                    wait_workers=WAIT_WORKERS, summary=None):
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
    from qauv.studies.campaigns.sweep import run_sweep

    tables, lengths = {}, set()
    for name in names or list(STUDIES):
        tables[name] = []
        for folder, spec in study_specs(name, stop_time):
            run_sweep(spec, out / name / folder, scheduler, workers, progress, wait_workers, summary)
            tables[name].append((spec, out / name / folder / "cases.csv"))
            lengths.add(spec.stop_time)
    facts = provenance(spec_fmus(spec for parts in tables.values() for spec, _ in parts))
    return write_sensitivity(out, {name: settings(parts) for name, parts in tables.items()}, sorted(lengths), facts)


def settings(parts):
    """[(label, {type: (x, y, z)})] of a study's sweeps [(SweepSpec, cases.csv)]: one entry per setting.

    A setting is one combination of the swept parameters other than the controller type (and the step of
    the sweep, when the study has several); its label names them. Settings with a failed case are left out.
    """
    import pandas as pd

    rows = []
    for spec, path in parts:
        cases = pd.read_csv(path)
        keys = [n for n in spec.swept if n != TYPE and n not in spec.linked]
        step = [("step", spec.step)] if len(parts) > 1 else []
        for values, group in cases.groupby(keys, sort=False) if keys else [((), cases)]:
            values = values if isinstance(values, tuple) else (values,)
            if (group["status"] != "ok").any() or sorted(group[TYPE]) != [1, 2, 3]:
                continue
            label = ", ".join(f"{LABELS.get(n, n)} = {_value(n, v)}" for n, v in step + list(zip(keys, values)))
            errors = {int(r[TYPE]): tuple(float(r[f"max_abs_e_{a}"]) for a in AXES) for _, r in group.iterrows()}
            rows.append((label or "default", errors))
    return rows


def _value(name, value):
    if name == "plant.psi_init":
        return f"π/2 {'+' if value >= math.pi / 2 else '−'} {abs(value - math.pi / 2):.2g}"
    if name == "controller.type2_derivative":
        return "backward" if value == 1 else "dirty"
    return f"{value:g}"


def closest(studies):
    """(distance, study, label, errors) of the setting closest to Table 2 over all studies."""
    return min(((table2_distance(e), name, label, e) for name, rows in studies.items() for label, e in rows),
               key=lambda item: item[0])


def write_sensitivity(out, studies, lengths, facts=None):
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


def sensitivity_lines(studies, lengths):
    """The Markdown of sensitivity.md (figures linked as figures/sensitivity_<study>.png); lengths: the runs' (s)."""
    order = " < ".join(f"Type {k}" for k in ORDER)
    every = [(name, label) for name, rows in studies.items() for label, e in rows if ordering_holds(e)]
    distance, best_study, best_label, best = closest(studies)
    count = sum(len(rows) for rows in studies.values())
    lines = [run_length(lengths), "",
             f"Settings run: {count}. The paper's ordering ({order} in max \\|y_e\\| and max \\|z_e\\|) holds in "
             f"{len(every)} of them" + (": " + "; ".join(f"{n}: {lab}" for n, lab in every) if every else "") + ".",
             "", f"Closest to Table 2: study {best_study}, {best_label} (largest relative difference "
             f"{distance:.2f}):", "", *table2_rows(best), ""]
    for name, rows in studies.items():
        lines += [f"### {STUDIES[name]} ({name})", "",
                  "| setting | " + " | ".join(f"T{k} max \\|e_x\\|, \\|e_y\\|, \\|e_z\\| (m)" for k in TABLE2)
                  + " | ordering | distance |", "|---|---|---|---|---|---|"]
        lines += [f"| {label} | " + " | ".join(", ".join(f"{v:.3f}" for v in e[k]) for k in TABLE2)
                  + f" | {'yes' if ordering_holds(e) else 'no'} | {table2_distance(e):.2f} |" for label, e in rows]
        lines += ["", f"![{STUDIES[name]}](figures/sensitivity_{name}.png)", ""]
    return lines


def sensitivity_figure(rows, path, title):
    """Each type's max |e_x|, |e_y|, |e_z| per setting, the paper's values dashed; `path`."""
    from matplotlib.figure import Figure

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
