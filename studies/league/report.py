"""DIR/league.csv, DIR/league.md and the league's figures, from the contestants' cases.csv.

league.md has per study one row per contestant, ranked: cases, failures,
median and worst steady_error, worst saturation_fraction, median
thrust_integral and, for the current study, the break speed beside V* (the
current speed the thrusters can hold, from `qauv limit`). Figures:
DIR/league_<study>.png, each metric against the study's first grid axis (the
current speed for `current`), the median over the other axes, one line per
contestant (worst dotted), V* marked; for a study of random draws, the spread
of each metric per contestant. Every number is computed from the cases.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import pandas as pd
from matplotlib.figure import Figure

from qauv.cosim.engine.provenance import markdown, provenance
from qauv.errors import ConfigurationError
from qauv.plant import VehicleParameters
from qauv.plant.limit import limit_speed
from qauv.studies.campaigns.cases_table import CASES_FILE
from qauv.studies.figures.file import save_figure
from qauv.studies.metrics import METRICS
from qauv.studies.robustness.study import STUDIES

if TYPE_CHECKING:
    from qauv.studies.campaigns.sweep_spec import SweepSpec

#: A case holds the path when it ran to the end with steady_error and saturation_fraction at most these.
HOLDS = {"steady_error": 0.15, "saturation_fraction": 0.05}
#: The current study's speed axis.
SPEED = "ocean.V_c_mean"
_DPI = 110


def league_table(out: Path, contestants: Iterable[str], specs: Mapping[str, SweepSpec]) -> pd.DataFrame:
    """The tidy table of every case of a league, from out/<contestant>/<study>/cases.csv.

    Parameters
    ----------
    out : pathlib.Path
        The league's folder.
    contestants : list of str
        The contestants' names, in the order of the rows.
    specs : dict
        {study name: SweepSpec}, in the order of the rows.

    Returns
    -------
    pandas.DataFrame
        Columns contestant, study, case, seed, the swept parameters, the metrics, status,
        wall_time, worker; sorted by contestant, study and case.
    """
    frames = []
    for contestant in contestants:
        for study in specs:
            path = out / contestant / study / CASES_FILE
            if path.exists():  # a league stopped before this sweep (cases not run) has none
                cases = pd.read_csv(path)
                frames.append(cases.assign(contestant=contestant, study=study).sort_values("case"))
    table = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=["contestant", "study", "case"])
    swept = [c for c in table.columns if "." in c]
    columns = ["contestant", "study", "case", "seed", *swept, *METRICS, "status", "wall_time", "worker"]
    return table.reindex(columns=columns)


def break_speed(cases: pd.DataFrame) -> float | None:
    """The largest current speed up to which every case, in every direction, holds the path (HOLDS).

    Parameters
    ----------
    cases : pandas.DataFrame
        One contestant's cases of the current study (columns ocean.V_c_mean, the metrics, status).

    Returns
    -------
    float or None
        The speed (m/s); None when the slowest speed already misses it.
    """
    held = None
    for speed, group in cases.groupby(SPEED, sort=True):
        if not _holds(group).all():
            break
        held = float(cast(float, speed))  # the group's key, a speed
    return held


def v_star_from_limit(path: str | PathLike[str], F_max: float) -> dict[str, float | None]:
    """{"zero roll": V*, "free roll": V*} (m/s) from limit.csv of `qauv limit`: the smallest speed beyond F_max.

    Parameters
    ----------
    path : path
        limit.csv with columns speed (m/s), peak_thrust_zero_roll and peak_thrust_free_roll (N).
    F_max : float
        The thrust limit (N).

    Returns
    -------
    dict
        Each V* linearly interpolated between the last speed within F_max and the first beyond it;
        None where no speed of the file needs more than F_max.
    """
    limit = _limit_table(path)
    v_star = {}
    for label, column in (("zero roll", "peak_thrust_zero_roll"), ("free roll", "peak_thrust_free_roll")):
        speed, peak = limit["speed"].to_numpy(), limit[column].to_numpy()
        beyond = (peak > F_max).nonzero()[0]
        if not beyond.size:
            v_star[label] = None
        elif beyond[0] == 0:
            v_star[label] = float(speed[0])
        else:
            k = beyond[0]
            v_star[label] = float(speed[k - 1] + (F_max - peak[k - 1]) * (speed[k] - speed[k - 1])
                                  / (peak[k] - peak[k - 1]))
    return v_star


def v_star(limit: Path | None) -> dict[str, float | None]:
    """{"zero roll": V*, "free roll": V*} (m/s) of the paper's vehicle: from limit.csv at `limit` (v_star_from_limit,
    F_max of VehicleParameters), else computed as `qauv limit` computes it (qauv.plant.limit).

    Parameters
    ----------
    limit : pathlib.Path or None
        limit.csv of `qauv limit`, or None to compute V*.

    Raises
    ------
    qauv.errors.ConfigurationError
        `limit` is not a file.
    """
    if limit is None:
        return {"zero roll": limit_speed(), "free roll": limit_speed(free_roll=True)}
    if not limit.is_file():
        raise ConfigurationError(f"--limit {limit}: no such file (expected limit.csv of `qauv limit`)")
    return v_star_from_limit(limit, VehicleParameters().F_max)


#: The columns of limit.csv that V* is read from.
LIMIT_COLUMNS = ("speed", "peak_thrust_zero_roll", "peak_thrust_free_roll")


def _limit_table(path: str | PathLike[str]) -> pd.DataFrame:
    """limit.csv as a DataFrame sorted by speed; ConfigurationError (one line) when it is not such a file."""
    expected = f"expected limit.csv of `qauv limit` (numeric columns {', '.join(LIMIT_COLUMNS)})"
    try:
        limit = pd.read_csv(path)
    except (OSError, ValueError, UnicodeDecodeError) as error:  # pandas' parser errors are ValueErrors
        raise ConfigurationError(f"--limit {path}: unreadable ({' '.join(str(error).split())}): {expected}") from None
    missing = [c for c in LIMIT_COLUMNS if c not in limit.columns]
    if missing or limit.empty:
        what = f"no column {', '.join(missing)}" if missing else "no rows"
        raise ConfigurationError(f"--limit {path}: {what}: {expected}")
    for column in LIMIT_COLUMNS:
        values = cast(pd.Series, pd.to_numeric(limit[column], errors="coerce"))  # a Series of a Series
        if values.isna().any():
            row = int(values.isna().to_numpy().argmax())
            raise ConfigurationError(f"--limit {path}: {column} on line {row + 2} is {limit[column].iloc[row]!r}: "
                                     f"{expected}")
        limit[column] = values
    return limit.sort_values("speed")


def write_league_report(out: Path, table: pd.DataFrame, specs: Mapping[str, SweepSpec],
                        v_star: Mapping[str, float | None] | None = None,
                        fmus: Mapping[str, Path] | None = None) -> list[Path]:
    """Write out/league.md and out/league_<study>.png.

    Parameters
    ----------
    out : pathlib.Path
        The league's folder.
    table : pandas.DataFrame
        The league's cases (league_table).
    specs : dict
        {study name: SweepSpec}.
    v_star : dict, optional
        {label: speed in m/s or None} from v_star_from_limit; None when not known.
    fmus : dict, optional
        {label: FMU path} of the contestants and the plant, whose facts open league.md (cosim.engine.provenance).

    Returns
    -------
    list of pathlib.Path
        league.md, then the figures.
    """
    lines = ["# Controller league", "", markdown(provenance(fmus)).rstrip(), "",
             "Generated by `qauv compare` from `league.csv` beside this report. Each contestant is a controller "
             "FMU in the paper's closed loop, run on the same cases and seeds; metrics are measured on the plant "
             "against the scenario's reference (docs/controllers.md §2). A case *holds* the path when it ran to "
             f"the end with {_holds_text()}. Contestants are ranked by failures, then median steady_error; a "
             "contestant none of whose cases ran to the end is listed below the ranking with its reasons (a "
             "`timeout`, a crash, the FMU's message).", ""]
    paths = []
    for study, spec in specs.items():
        cases = cast(pd.DataFrame, table[table["study"] == study])  # the rows the mask selects
        lines += [f"## {study}: {STUDIES.get(study, study)}", "",
                  f"{cases['case'].nunique()} cases per contestant, {spec.stop_time:g} s at {spec.step:g} s, "
                  f"steady state from t = {spec.t_steady:g} s.", "", *_ranking(cases, study == "current"), ""]
        if study == "current":
            lines += [_v_star_text(v_star), ""]
        paths.append(_figure(out / f"league_{study}.png", study, spec, cases, v_star if study == "current" else None))
    (out / "league.md").write_text("\n".join(lines) + "\n")
    return [out / "league.md", *paths]


def contestant_summary(cases: pd.DataFrame) -> dict[str, Any]:
    """The numbers of one contestant's row of league.md for one study.

    Parameters
    ----------
    cases : pandas.DataFrame
        Its cases of that study.

    Returns
    -------
    dict
        cases, failed, steady_error_median, steady_error_worst, saturation_fraction_worst,
        thrust_integral_median (over the cases that ran to the end).
    """
    ok = cast(pd.DataFrame, cases[cases["status"] == "ok"])  # the rows the mask selects
    return {"cases": len(cases), "failed": len(cases) - len(ok),
            "steady_error_median": ok["steady_error"].median(), "steady_error_worst": ok["steady_error"].max(),
            "saturation_fraction_worst": ok["saturation_fraction"].max(),
            "thrust_integral_median": ok["thrust_integral"].median()}


def _ranking(cases: pd.DataFrame, with_speed: bool) -> list[str]:
    rows, others = [], []
    for name, group in cases.groupby("contestant", sort=False):
        if not (group["status"] == "ok").any():
            others.append(f"- {name}: not ranked, none of its {len(group)} cases ran to the end: {_reasons(group)}")
            continue
        summary = contestant_summary(group)
        if with_speed:
            summary["break_speed"] = break_speed(group)
        rows.append((name, summary))
    rows.sort(key=lambda row: (row[1]["failed"], _key(row[1]["steady_error_median"])))
    head = ["rank", "contestant", "cases", "failed", "steady_error median (m)", "steady_error worst (m)",
            "saturation_fraction worst", "thrust_integral median (N.s)"] + (["break speed (m/s)"] if with_speed else [])
    text = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for rank, (name, s) in enumerate(rows, 1):
        cells = [str(rank), name, str(s["cases"]), str(s["failed"])]
        cells += [_g(s[k]) for k in ("steady_error_median", "steady_error_worst", "saturation_fraction_worst",
                                     "thrust_integral_median")]
        if with_speed:
            cells.append("none" if s["break_speed"] is None else _g(s["break_speed"]))
        text.append("| " + " | ".join(cells) + " |")
    return (text if rows else ["No contestant had a case that ran to the end."]) + ([""] + others if others else [])


def _reasons(cases: pd.DataFrame, most: int = 2) -> str:
    """The `most` commonest statuses of failed cases, with their counts, as one line."""
    counts = cases["status"].value_counts()
    text = "; ".join(f"{n} × {status}" for status, n in counts.head(most).items())
    return text + (f"; and {counts.iloc[most:].sum()} more" if len(counts) > most else "")


def _figure(path: Path, study: str, spec: SweepSpec, cases: pd.DataFrame,
            v_star: Mapping[str, float | None] | None) -> Path:
    metrics = list(METRICS)
    rows = -(-len(metrics) // 3)
    fig = Figure(figsize=(11, 3.25 * rows))
    fig.suptitle(f"{study}: one line per contestant" + (" (median; worst dotted)" if spec.grid else ""))
    axis = next(iter(spec.grid), None)
    for k, metric in enumerate(metrics):
        ax = fig.add_subplot(rows, 3, k + 1)
        label = f"{metric} ({METRICS[metric]})"
        groups = list(cases.groupby("contestant", sort=False))
        if axis:
            for name, group in groups:
                by = group[group["status"] == "ok"].groupby(axis)[metric]
                line, = ax.plot(by.median().index, by.median().to_numpy(), "o-", ms=3, lw=1, label=name)
                ax.plot(by.max().index, by.max().to_numpy(), ":", lw=1, color=line.get_color())
            for i, (label_v, speed) in enumerate((v_star or {}).items()):
                if speed is not None:  # the labels one below the other: the two V* lie 0.04 m/s apart
                    ax.axvline(speed, color="k", ls="--", lw=0.8)
                    ax.text(speed, 1 - 0.07 * i, f" V* {label_v}", transform=ax.get_xaxis_transform(), fontsize=6,
                            va="top")
            ax.set(xlabel=axis, ylabel=label)
        else:
            data = [group.loc[group["status"] == "ok", metric].to_numpy() for _, group in groups]
            ax.boxplot(data)
            ax.set_xticks(range(1, len(groups) + 1), [cast(str, name) for name, _ in groups])  # contestant names
            ax.set(ylabel=label)
        ax.grid(True, lw=0.3)
        if k == 0 and axis:
            ax.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path, _DPI)


def _holds(cases: pd.DataFrame) -> pd.Series:
    holds = cases["status"] == "ok"
    for metric, limit in HOLDS.items():
        holds &= cast(pd.Series, pd.to_numeric(cases[metric])) <= limit  # a Series of a Series
    return holds


def _holds_text() -> str:
    return " and ".join(f"{m} ≤ {_g(v)}{'' if METRICS[m] == '1' else ' ' + METRICS[m]}" for m, v in HOLDS.items())


def _v_star_text(v_star: Mapping[str, float | None] | None) -> str:
    if not v_star:
        return ("V* (the current speed the thrusters can hold, `qauv limit`): not given; pass `--limit "
                "DIR/limit.csv` to print it beside the break speeds.")
    parts = [f"{label} {'beyond the speeds computed' if v is None else _g(v) + ' m/s'}" for label, v in v_star.items()]
    return "V*, the smallest current speed at which the trim needs more than F_max (`qauv limit`): " + \
        ", ".join(parts) + "."


def _key(value: float) -> float:
    return float("inf") if pd.isna(value) else value


def _g(x: float | None) -> str:
    return "–" if x is None or pd.isna(x) else f"{x:.4g}"
