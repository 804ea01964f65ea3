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

This module has the studies and the text of sensitivity.md, for `qauv paper` to parse its arguments without
distributed, pandas or matplotlib; qauv.studies.paper.sensitivity_campaign runs the studies and writes the report.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from importlib.resources import files
from typing import TYPE_CHECKING

from qauv.errors import ConfigurationError
from qauv.studies.campaigns.sweep_spec import SweepSpec, parse_spec, tomllib
from qauv.studies.paper.validation import ORDER, TABLE2, ordering_holds, run_length, table2_distance, table2_rows

if TYPE_CHECKING:
    from qauv.studies.paper.validation import Errors

    # One setting of a study: its label and {controller type: (max |e_x|, |e_y|, |e_z|)} in m.
    Setting = tuple[str, Errors]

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


def study_specs(name: str, stop_time: float | None = None) -> list[tuple[str, SweepSpec]]:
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


def closest(studies: Mapping[str, Sequence[Setting]]) -> tuple[float, str, str, Errors]:
    """(distance, study, label, errors) of the setting closest to Table 2 over all studies."""
    return min(((table2_distance(e), name, label, e) for name, rows in studies.items() for label, e in rows),
               key=lambda item: item[0])


def sensitivity_lines(studies: Mapping[str, Sequence[Setting]], lengths: list[float]) -> list[str]:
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
