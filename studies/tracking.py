"""Tracking measures of a closed-loop result: position errors, transient, steady state.

They read the controller's diagnostic outputs (e_x, e_y, e_z = position minus
reference, psi_ref) and the plant's outputs from a `cosim.results.Result`,
under the instance names of the paper's system. Given the scenario's reference
trajectory they also measure the plant's own position against it (the true
error, which differs from the controller's where it reads an estimate).
"""
from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from qauv.cosim.engine.results import Result
from qauv.studies.metrics import position_errors

if TYPE_CHECKING:
    from numpy.typing import NDArray

#: Time (s after the start) taken as the end of the start-up transient; runs
#: shorter than twice this take their first half as the transient.
TRANSIENT = 100.0
ERRORS = ("e_x", "e_y", "e_z")
#: The scenario's reference trajectory: t (s) -> (x_d, y_d, z_d, ...) in m (qauv.studies.scenario.scenario_reference).
Reference = Callable[[float], Sequence[float]]


@dataclass(frozen=True)
class Tracking:
    """Max |e_x|, |e_y|, |e_z| (m) over the run and after the transient, and the steady-state error norm."""

    max_error: tuple[float, ...]
    max_error_after: tuple[float, ...]
    steady_error: float  # mean |(e_x, e_y, e_z)| after the transient, m
    transient_end: float  # s
    true_steady_error: float | None = None  # mean |plant position - reference| after the transient, m (if asked)


def transient_end(time: Sequence[float] | NDArray[np.float64]) -> float:
    """End of the start-up transient (s) for a run over the times `time`."""
    start, stop = time[0], time[-1]
    return start + transient_length(stop - start)


def transient_length(duration: float) -> float:
    """The start-up transient (s) of a run of `duration` s: TRANSIENT, or half the run when that is shorter."""
    return min(TRANSIENT, duration / 2)


def errors(result: Result, controller: str = "controller") -> NDArray[np.float64]:
    """(rows, 3) array of the position errors e_x, e_y, e_z (m)."""
    return np.column_stack([result[f"{controller}.{e}"] for e in ERRORS])


def yaw_error(result: Result, plant: str = "plant", controller: str = "controller") -> NDArray[np.float64]:
    """psi - psi_ref (rad), both unwrapped."""
    return result[f"{plant}.psi"] - result[f"{controller}.psi_ref"]


def after_transient(result: Result) -> NDArray[np.bool_]:
    """Boolean mask of the rows after the start-up transient."""
    return result.time >= transient_end(result.time)


def tracking(result: Result, controller: str = "controller", reference: Reference | None = None) -> Tracking:
    """The Tracking measures of `result`; with `reference`, the true steady error too."""
    e = np.abs(errors(result, controller))
    after = after_transient(result)
    true = (None if reference is None
            else float(np.linalg.norm(position_errors(result, reference)[after], axis=1).mean()))
    return Tracking(max_error=tuple(map(float, e.max(axis=0))), max_error_after=tuple(map(float, e[after].max(axis=0))),
                    steady_error=float(np.linalg.norm(e[after], axis=1).mean()),
                    transient_end=float(transient_end(result.time)), true_steady_error=true)


class TrackingSummary:
    """The Tracking measures of a run computed as it goes, from every row (an observer of row_sinks.Observed).

    Needs only a few numbers whatever the run's length. The transient ends at
    transient_end of the planned run [start, stop] (s); `tracking()` of the whole
    result takes the run's last row instead, the same unless an FMU ended the run early.
    """

    def __init__(self, names: Iterable[str], units: Iterable[str], start: float, stop: float,
                 controller: str = "controller", reference: Reference | None = None) -> None:
        self.names, self.units, self.controller, self.reference = list(names), list(units), controller, reference
        self.end = transient_end((start, stop))
        self.max_error = self.max_after = np.zeros(3)
        self.total, self.true_total, self.count, self.last_time = 0.0, 0.0, 0, start

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        if len(rows) == 0:
            return
        block = Result(self.names, self.units, np.asarray(rows))
        e = np.abs(errors(block, self.controller))
        after = block.time >= self.end
        self.max_error = np.maximum(self.max_error, e.max(axis=0))
        if after.any():
            self.max_after = np.maximum(self.max_after, e[after].max(axis=0))
            self.total += float(np.linalg.norm(e[after], axis=1).sum())
            self.count += int(after.sum())
            if self.reference is not None:
                self.true_total += float(np.linalg.norm(position_errors(block, self.reference)[after], axis=1).sum())

    def close(self) -> None:
        pass

    def tracking(self) -> Tracking:
        """The Tracking measures of the rows so far (steady_error NaN before the transient's end)."""
        def mean(total: float) -> float:
            return total / self.count if self.count else float("nan")

        return Tracking(max_error=tuple(self.max_error.tolist()), max_error_after=tuple(self.max_after.tolist()),
                        steady_error=mean(self.total), transient_end=float(self.end),
                        true_steady_error=None if self.reference is None else mean(self.true_total))
