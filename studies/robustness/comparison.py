"""DIR/comparison.md and DIR/current.png: controller types side by side on the robustness studies.

`qauv robustness --types 3 4` runs every study once per type into
DIR/type<N>/ and writes these from the cases.csv files there. Every number is
computed from those files; V* is the physical limit of `qauv.plant.limit`
(docs/model.md §12).
"""
from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping
from pathlib import Path
from typing import cast

import pandas as pd
from matplotlib.figure import Figure

from qauv.cosim.engine.provenance import markdown, provenance
from qauv.plant import Vehicle, VehicleParameters
from qauv.plant.limit import peak_thrust
from qauv.studies.campaigns.cases_table import CASES_FILE
from qauv.studies.figures.file import save_figure

#: A current speed holds when every direction keeps steady_error and saturation_fraction within these.
HOLDS = {"steady_error": 0.15, "saturation_fraction": 0.05}
SPEED, DIRECTION, LAG = "ocean.V_c_mean", "ocean.beta_c_mean", "plant.T_thruster"
MAX_ERRORS = ("max_abs_e_x", "max_abs_e_y", "max_abs_e_z")
#: Points of the revolution for a still-water trim: in still water every point is the same trim.
TRIM_POINTS = 1


def type_tables(out: Path, types: Iterable[int], names: Collection[str]) -> dict[int, dict[str, pd.DataFrame]]:
    """{type: {study: DataFrame of out/type<N>/<study>/cases.csv}} for the studies that ran."""
    return {t: {n: pd.read_csv(out / f"type{t}" / n / CASES_FILE) for n in names
                if (out / f"type{t}" / n / CASES_FILE).exists()} for t in types}


def break_speed(cases: pd.DataFrame) -> float | None:
    """The largest speed (m/s) up to which every case of every speed holds (HOLDS, no failure); None if 0 does not."""
    held = None
    for speed, group in cases.groupby(SPEED, sort=True):
        if not ((group["status"] == "ok").all()
                and all((cast(pd.Series, pd.to_numeric(group[m])) <= limit).all()  # a Series of a Series
                        for m, limit in HOLDS.items())):
            break
        held = float(cast(float, speed))  # the group's key, a speed
    return held


def _at(cases: pd.DataFrame, column: str, value: float) -> pd.DataFrame:
    return cast(pd.DataFrame, cases[(cases[column] - value).abs() < 1e-12])  # the rows the mask selects


def target_rows(tables: Mapping[int, Mapping[str, pd.DataFrame]]) -> list[tuple[str, dict[int, str]]]:
    """[(case, {type: text})]: the figures docs/robustness.md states its targets in, per type."""
    rows = []

    def add(label: str, study: str, pick: Callable[[pd.DataFrame], str]) -> None:
        texts = {t: pick(studies[study]) for t, studies in tables.items() if study in studies}
        if texts:
            rows.append((label, texts))

    ok = lambda cases: cases[cases["status"] == "ok"]
    add("still water (current study, V = 0)", "current", lambda c: "steady {:.3f} m; max abs e_x, e_y, e_z "
        "{:.3f}, {:.3f}, {:.3f} m".format(ok(_at(c, SPEED, 0.0))["steady_error"].max(),
                                          *(ok(_at(c, SPEED, 0.0))[m].max() for m in MAX_ERRORS)))
    for speed in sorted({0.1, 0.15, 0.2}):
        add(f"constant {speed:g} m/s, every direction", "current",
            lambda c, v=speed: _worst(_at(c, SPEED, v)) if len(_at(c, SPEED, v)) else "–")
    add("Gauss–Markov around 0.2 m/s", "gauss_markov", lambda c: f"median steady {ok(c)['steady_error'].median():.3g} m"
        f" (worst {ok(c)['steady_error'].max():.3g}); {int((c['status'] != 'ok').sum())} failed")
    add("plant parameters ±20 %", "model", lambda c: f"median steady {ok(c)['steady_error'].median():.3g} m, "
        f"worst {ok(c)['steady_error'].max():.3g} m; {int((c['status'] != 'ok').sum())} failed")
    add("plant parameters ±20 %, only the samples whose still-water trim needs ≤ F_max", "model", _within_limit)
    add("thruster lag 0.2 s", "thruster_lag", lambda c: f"steady {ok(_at(c, LAG, 0.2))['steady_error'].max():.3f} m, "
        f"saturation {ok(_at(c, LAG, 0.2))['saturation_fraction'].max():.3f}" if len(_at(c, LAG, 0.2)) else "–")
    add("break speed (every direction: steady ≤ 0.15 m, saturation ≤ 0.05)", "current",
        lambda c: "below the smallest speed" if break_speed(c) is None else f"{break_speed(c):g} m/s")
    return rows


def trim_peaks(cases: pd.DataFrame) -> pd.Series:
    """The peak thrust (N) of the still-water trim on the spiral of each case's drawn plant (docs/model.md §12)."""
    names = [c for c in cases.columns if c.startswith("plant.")]
    return pd.Series([peak_thrust(0.0, vehicle=Vehicle(VehicleParameters(**{n[6:]: float(row[n]) for n in names})),  # pyright: ignore[reportArgumentType] (row[n]: a number)
                                  points=TRIM_POINTS) for _, row in cases.iterrows()], index=cases.index)


def _within_limit(cases: pd.DataFrame) -> str:
    peaks = trim_peaks(cases)
    F_max = Vehicle().F_max
    held = cast(pd.DataFrame, cases[(peaks <= F_max) & (cases["status"] == "ok")])  # the rows the mask selects
    return (f"{len(held)} of {len(cases)} samples (the others need {peaks[peaks > F_max].min():.1f}–"
            f"{peaks.max():.1f} N): median steady {held['steady_error'].median():.3g} m, "
            f"worst {held['steady_error'].max():.3g} m" if len(held) < len(cases) else "every sample")


def _worst(cases: pd.DataFrame) -> str:
    ok = cases[cases["status"] == "ok"]
    return (f"worst steady {ok['steady_error'].max():.3g} m, worst saturation {ok['saturation_fraction'].max():.3f}; "
            f"{len(cases) - len(ok)} failed")


def write_comparison(out: Path, tables: Mapping[int, Mapping[str, pd.DataFrame]],
                     v_star: tuple[float | None, float | None]) -> list[Path]:
    """Write out/comparison.md and out/current.png; return their paths. v_star: (zero roll, free roll) in m/s."""
    types = list(tables)
    lines = ["# Robustness: controller types compared", "", markdown(provenance()).rstrip(), "",
             f"Generated by `qauv robustness --types {' '.join(map(str, types))}` from the `cases.csv` files under "
             + ", ".join(f"`type{t}/`" for t in types) + " (each type's own report: `type<N>/robustness.md`).",
             "", "V* (`qauv limit`, docs/model.md §12), the smallest current speed at which the quasi-steady trim "
             f"needs more than F_max: {_speed(v_star[0])} with roll held at zero, {_speed(v_star[1])} with roll free.",
             "", "| case | " + " | ".join(f"Type {t}" for t in types) + " |", "|---|" + "---|" * len(types)]
    for label, texts in target_rows(tables):
        lines.append(f"| {label} | " + " | ".join(texts.get(t, "–") for t in types) + " |")
    paths = [out / "comparison.md"]
    paths[0].write_text("\n".join(lines) + "\n")
    if any("current" in studies for studies in tables.values()):
        paths.append(current_figure({t: s["current"] for t, s in tables.items() if "current" in s}, v_star,
                                    out / "current.png"))
    return paths


def _speed(v: float | None) -> str:
    return "none up to 0.5 m/s" if v is None else f"{v:.3f} m/s"


def current_figure(cases_by_type: Mapping[int, pd.DataFrame], v_star: tuple[float | None, float | None],
                   path: Path) -> Path:
    """Worst steady error and saturation over the directions against the current speed, per type, with V*."""
    fig = Figure(figsize=(9.0, 3.6))
    axes = fig.subplots(1, 2)
    for t, cases in cases_by_type.items():
        worst = cases[cases["status"] == "ok"].groupby(SPEED)[["steady_error", "saturation_fraction"]].max()
        axes[0].semilogy(worst.index, worst["steady_error"], "o-", label=f"Type {t}")
        axes[1].plot(worst.index, worst["saturation_fraction"], "o-", label=f"Type {t}")
    for ax, (metric, limit), unit in zip(axes, HOLDS.items(), ("m", "")):
        ax.axhline(limit, color="k", lw=0.8, ls="--", label=f"{metric} = {limit:g}")
        for v, style, label in zip(v_star, ("-.", ":"), ("V* roll zero", "V* roll free")):
            if v is not None:
                ax.axvline(v, color="0.4", lw=1.0, ls=style, label=f"{label} {v:.3f} m/s")
        ax.set_xlabel("current speed (m/s)")
        ax.set_ylabel(f"worst {metric} over the directions{' (' + unit + ')' if unit else ''}")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path, 120)
