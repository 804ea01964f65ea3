"""The paper's Section 5 as data: Table 2 and the qualitative claims, each with the criterion that judges it.

`qauv paper` compares its runs (qauv.studies.paper.study) with them and writes
DIR/validation.md: Table 2 beside ours (ratio ours / paper), and per claim
the criterion, our numbers and whether our run shows it. The sensitivity
study (qauv.studies.paper.sensitivity) uses TABLE2, ORDER and table2_distance.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from qauv.cosim.engine.provenance import markdown
from qauv.studies.paper.cases import BASE, RATES
from qauv.studies.tracking import after_transient, yaw_error

if TYPE_CHECKING:
    from os import PathLike
    from typing import TypeVar

    from numpy.typing import NDArray

    from qauv.cosim.engine.results import Result

    _T = TypeVar("_T")
    _P = TypeVar("_P", bound="str | PathLike[str]")
    # The campaign's runs by name, and the plant's thrust limits (F_min, F_max) in N.
    Runs = Mapping[str, Result]
    Limits = tuple[float, float]
    # {controller type: (max |e_x|, max |e_y|, max |e_z|)} in m.
    Errors = Mapping[int, Sequence[float]]

#: The paper's Table 2: max |x_e|, |y_e|, |z_e| over the 600-s run (m), by controller type.
TABLE2 = {1: (0.10, 0.75, 0.35), 2: (0.12, 0.83, 0.43), 3: (0.10, 0.61, 0.19)}
AXES = "xyz"
#: The paper's ordering (Section 5): best to worst, in the axes where it claims it.
ORDER, ORDER_AXES = (3, 1, 2), "yz"
#: Bounds of the convergence criteria.
ROLL_BOUND = 0.005  # rad: roll has converged once |phi| stays below this
PITCH_BOUND = 0.005  # rad: pitch has converged once |theta - steady pitch| stays below this
SURGE_BOUND = 0.01  # m/s: surge has converged once |u - steady surge| stays below this
YAW_BOUND = 0.1  # rad: the steady yaw error is 2k pi (or (2k + 1) pi) within this
STARTUP = 20.0  # s: the start-up, after which the commands must lie within the thrust limits
STEADY_WINDOW = 100.0  # s: the steady value of a signal is its mean over the run's last STEADY_WINDOW
#: The length of the paper's runs (s), which its Table 2 holds.
PAPER_STOP = 600.0


def max_errors(result: Result) -> tuple[float, ...]:
    """(max |e_x|, max |e_y|, max |e_z|) over the run (m), the quantity of Table 2."""
    return tuple(float(np.abs(result[f"controller.e_{a}"]).max()) for a in AXES)


def table2_distance(errors: Errors) -> float:
    """The largest relative difference |ours - paper| / paper over the nine numbers of Table 2.

    Parameters
    ----------
    errors : dict
        {controller type: (max |e_x|, max |e_y|, max |e_z|)} in m, for types 1, 2 and 3.

    Returns
    -------
    float
    """
    return max(abs(ours - paper) / paper for k in TABLE2 for ours, paper in zip(errors[k], TABLE2[k]))


def ordered(values: Mapping[int, float], order: Sequence[int] = ORDER) -> bool:
    """True when `values` {type: number} increase strictly along `order` (best first)."""
    return all(values[a] < values[b] for a, b in zip(order, order[1:]))


def ordering_holds(errors: Errors) -> bool:
    """True when the max errors {type: (x, y, z)} follow the paper's ORDER in every axis of ORDER_AXES."""
    return all(ordered({k: e[AXES.index(a)] for k, e in errors.items()}) for a in ORDER_AXES)


def settle_time(time: NDArray[np.float64], signal: NDArray[np.float64], bound: float) -> float:
    """The time (s) after which |signal| stays below `bound`; inf when it is above at the end.

    Parameters
    ----------
    time, signal : numpy.ndarray
        Samples of a signal.
    bound : float
        The band half-width, in the signal's unit.

    Returns
    -------
    float
        time[0] when it never leaves the band, else the first sample after its last exit.
    """
    outside = np.flatnonzero(np.abs(signal) >= bound)
    if not outside.size:
        return float(time[0])
    last = outside[-1]
    return math.inf if last == len(time) - 1 else float(time[last + 1])


def steady_value(result: Result, name: str) -> float:
    """Mean of column `name` over the run's last STEADY_WINDOW seconds."""
    t = result.time
    return float(result[name][t >= t[-1] - STEADY_WINDOW].mean())


def roll_settle(result: Result) -> float:
    """Time (s) after which |phi| stays below ROLL_BOUND."""
    return settle_time(result.time, result["plant.phi"], ROLL_BOUND)


def pitch_settle(result: Result) -> float:
    """Time (s) after which |theta - steady pitch| stays below PITCH_BOUND."""
    return settle_time(result.time, result["plant.theta"] - steady_value(result, "plant.theta"), PITCH_BOUND)


def surge_settle(result: Result) -> float:
    """Time (s) after which |u - steady surge| stays below SURGE_BOUND."""
    return settle_time(result.time, result["plant.u"] - steady_value(result, "plant.u"), SURGE_BOUND)


def unsaturated_after(result: Result, F_min: float, F_max: float) -> float:
    """Time (s) after which every commanded thrust F1..F4 stays within [F_min, F_max]; its start if always."""
    F = np.column_stack([result[f"controller.F{i}"] for i in range(1, 5)])
    excess = np.maximum(F - F_max, F_min - F).max(axis=1)
    return settle_time(result.time, np.where(excess > 0, 1.0, 0.0), 0.5)


def max_z1(result: Result) -> float:
    """max over the run of |z1| (m), Fig. 7d."""
    return float(np.linalg.norm(np.column_stack([result[f"controller.z1_{i}"] for i in (1, 2, 3)]), axis=1).max())


def steady_yaw_error(result: Result) -> float:
    """Mean of psi - psi_ref after the transient, wrapped to (-pi, pi] (rad)."""
    e = yaw_error(result)[after_transient(result)].mean()
    return float(math.remainder(e, 2 * math.pi))


def mean_abs_pitch(result: Result) -> float:
    """Mean |theta| after the transient (rad)."""
    return float(np.abs(result["plant.theta"][after_transient(result)]).mean())


@dataclass(frozen=True)
class Verdict:
    """Whether our runs show a claim, and the numbers that decide it (Markdown)."""

    holds: bool
    evidence: str


@dataclass(frozen=True)
class Claim:
    """One claim of Section 5: where it is made, what it says, the criterion and its judge judge(runs, limits)."""

    source: str
    claim: str
    criterion: str
    judge: Callable[[Runs, Limits], Verdict]


def _types(runs: Runs, measure: Callable[[Result], _T]) -> dict[int, _T]:
    return {k: measure(runs[f"type{k}"]) for k in (1, 2, 3)}


def _listing(values: Mapping[int, float], unit: str, digits: int = 3) -> str:
    return ", ".join(f"T{k} {_number(v, digits)}{'' if math.isinf(v) else unit}" for k, v in values.items())


def _number(value: float, digits: int = 3) -> str:
    return "never" if math.isinf(value) else f"{value:.{digits}g}"


def _ordered_claim(measure: Callable[[Result], float], unit: str) -> Callable[[Runs, Limits], Verdict]:
    def judge(runs: Runs, limits: Limits) -> Verdict:
        values = _types(runs, measure)
        return Verdict(ordered(values), _listing(values, unit))
    return judge


def _best_in_yz(runs: Runs, limits: Limits) -> Verdict:
    errors = _types(runs, max_errors)
    holds = all(errors[3][i] < min(errors[1][i], errors[2][i]) for i in (1, 2))
    return Verdict(holds, "; ".join(f"max \\|{a}_e\\| " + _listing({k: e[i] for k, e in errors.items()}, " m")
                                    for i, a in enumerate(AXES) if a in ORDER_AXES))


def _error_order(runs: Runs, limits: Limits) -> Verdict:
    errors = _types(runs, max_errors)
    z1 = _types(runs, max_z1)
    holds = ordering_holds(errors) and ordered(z1)
    return Verdict(holds, f"y: {_listing({k: e[1] for k, e in errors.items()}, ' m')}; "
                          f"z: {_listing({k: e[2] for k, e in errors.items()}, ' m')}; "
                          f"max \\|z1\\|: {_listing(z1, ' m')}")


def _inputs(runs: Runs, limits: Limits) -> Verdict:
    values = _types(runs, lambda r: unsaturated_after(r, *limits))
    return Verdict(values[3] < min(values[1], values[2]), _listing(values, " s"))


def _within_limits(runs: Runs, limits: Limits) -> Verdict:
    values = _types(runs, lambda r: unsaturated_after(r, *limits))
    return Verdict(all(v <= STARTUP for v in values.values()), _listing(values, " s"))


def _pitch_grows_with_rate(runs: Runs, limits: Limits) -> Verdict:
    labels = [c.label for c in RATES] + ["0.01π rad/s"]
    values = [mean_abs_pitch(runs[c.name]) for c in RATES + [BASE]]
    holds = all(a < b for a, b in zip(values, values[1:]))
    return Verdict(holds, ", ".join(f"{label}: {v:.3f} rad" for label, v in zip(labels, values)))


def _signum(runs: Runs, limits: Limits) -> Verdict:
    plus, signum, plain = (steady_yaw_error(runs[n]) for n in ("type3", "delta_neg_signum", "delta_neg_no_signum"))
    holds = abs(plus) < YAW_BOUND and abs(signum) < YAW_BOUND and math.pi - abs(plain) < YAW_BOUND
    return Verdict(holds, f"δ = 0.1: {plus:.3f} rad; δ = −0.1 with sgn(δ): {signum:.3f} rad; "
                          f"without: {plain:.3f} rad")


def _antiwindup(runs: Runs, limits: Limits) -> Verdict:
    with_, without = (unsaturated_after(runs[n], *limits) for n in ("type3", "no_antiwindup"))
    return Verdict(with_ < without, f"with anti-windup {_number(with_)} s, without {_number(without)} s")


#: The claims of Section 5 in the paper's order.
CLAIMS = (
    Claim("Table 2", "Type 3 has the smallest maximum errors in y and z",
          "max \\|y_e\\| and max \\|z_e\\| over the run: Type 3 below Types 1 and 2", _best_in_yz),
    Claim("Fig. 7", "in error peak Type 3 is best, then Type 1, then Type 2",
          "max \\|y_e\\|, max \\|z_e\\| and max \\|z1\\| over the run each ordered Type 3 < Type 1 < Type 2",
          _error_order),
    Claim("Fig. 8a", "roll converges fastest with Type 3, then Type 1, then Type 2",
          f"the time after which \\|φ\\| stays below {ROLL_BOUND} rad, ordered Type 3 < Type 1 < Type 2",
          _ordered_claim(roll_settle, " s")),
    Claim("Fig. 8b", "pitch converges fastest with Type 3, then Type 1, then Type 2",
          f"the time after which \\|θ − θ_steady\\| stays below {PITCH_BOUND} rad (θ_steady: the mean over the "
          f"last {STEADY_WINDOW:g} s), ordered Type 3 < Type 1 < Type 2", _ordered_claim(pitch_settle, " s")),
    Claim("Fig. 9", "Type 3 performs better in the velocities",
          f"the time after which \\|u − u_steady\\| stays below {SURGE_BOUND} m/s, ordered Type 3 < Type 1 < Type 2",
          _ordered_claim(surge_settle, " s")),
    Claim("Fig. 10", "Type 3 performs better in the control inputs",
          "the time after which every commanded thrust stays within [F_min, F_max]: Type 3 earliest", _inputs),
    Claim("Fig. 10a–c", "the thrusts stay within their limits, by virtue of the anti-windup",
          f"every commanded thrust within [F_min, F_max] from t = {STARTUP:g} s on, all three types",
          _within_limits),
    Claim("Fig. 8d", "the faster the spiral's angular rate, the larger the pitch angle",
          "mean \\|θ\\| after the transient increases strictly with the rate 0.004π … 0.01π rad/s (Type 3)",
          _pitch_grows_with_rate),
    Claim("Fig. 11", "with sgn(δ) the yaw error converges to 2kπ whatever the sign of δ; without it, δ < 0 "
          "gives (2k + 1)π", f"the mean yaw error after the transient, wrapped to (−π, π], within {YAW_BOUND} rad "
          "of 0 for δ = 0.1 and for δ = −0.1 with sgn(δ), and of ±π for δ = −0.1 without", _signum),
    Claim("Fig. 12", "with the anti-windup the commands leave saturation earlier (a limited effect)",
          "the time after which every commanded thrust stays within the limits: earlier with the anti-windup "
          "than without (Type 3)", _antiwindup),
)


def judge_claims(runs: Runs, limits: Limits) -> list[tuple[Claim, Verdict]]:
    """[(Claim, Verdict)] of every claim; `runs`: {run name: Result} of the campaign, `limits`: (F_min, F_max)."""
    return [(claim, claim.judge(runs, limits)) for claim in CLAIMS]


def table2_rows(errors: Errors) -> list[str]:
    """Markdown rows of Table 2 beside ours: per type and axis the paper's value, ours and ours / paper."""
    lines = ["| controller | axis | paper (m) | ours (m) | ours / paper |", "|---|---|---|---|---|"]
    for k, paper in TABLE2.items():
        for axis, p, ours in zip(AXES, paper, errors[k]):
            lines.append(f"| Type {k} | max \\|{axis}_e\\| | {p:.2f} | {ours:.3f} | {ours / p:.2f} |")
    return lines


def run_length(lengths: list[float]) -> str:
    """The sentence a report states the length of its runs with; shorter runs than the paper's are a smoke run.

    Parameters
    ----------
    lengths : list of float
        The stop times of the report's runs (s), ascending.

    Returns
    -------
    str
    """
    length = " and ".join(f"{t:g}" for t in lengths)
    short = "" if lengths == [PAPER_STOP] else (f", shorter than the paper's {PAPER_STOP:g} s: a smoke run whose "
                                                 "errors are not comparable with Table 2")
    return f"Every run {length} s{short}."


def write_validation(path: _P, runs: Runs, limits: Limits, stop_time: float,
                     facts: Mapping[str, Any] | None = None) -> _P:
    """DIR/validation.md of the paper campaign: Table 2 beside ours and every claim judged.

    Parameters
    ----------
    path : path-like
        The file to write.
    runs : dict
        {run name: Result} of the campaign (qauv.studies.paper.cases.CASES).
    limits : tuple
        (F_min, F_max) of the plant (N).
    stop_time : float
        Length of the runs (s), stated in the file.
    facts : dict, optional
        The campaign's provenance (cosim.engine.provenance), below the title.

    Returns
    -------
    path-like
        `path`.
    """
    errors = _types(runs, max_errors)
    verdicts = judge_claims(runs, limits)
    lines = [f"# Section 5 of the paper beside our runs ({stop_time:g} s)", "",
             *([markdown(facts).rstrip("\n"), ""] if facts else []), run_length([stop_time]), "",
             "## Table 2: maximum absolute position errors over the run", "", *table2_rows(errors), "",
             f"Largest relative difference over the nine numbers: {table2_distance(errors):.2f}. "
             f"The paper's ordering (Type 3 < Type 1 < Type 2 in max \\|y_e\\| and max \\|z_e\\|) "
             f"{'holds' if ordering_holds(errors) else 'does not hold'} here.", "",
             "## The claims of Section 5", "",
             f"{sum(v.holds for _, v in verdicts)} of {len(verdicts)} claims shown by our runs.", "",
             "| where | claim | criterion | ours | shown |", "|---|---|---|---|---|"]
    lines += [f"| {c.source} | {c.claim} | {c.criterion} | {v.evidence} | {'yes' if v.holds else 'no'} |"
              for c, v in verdicts]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path
