"""Real-time pacing of the master: each communication step held to the wall clock (docs/hardware-in-the-loop.md §2).

Step k ends at the absolute deadline origin + (k + 1) h / factor on the
monotonic clock, the origin taken when the first step starts: a step that
ends early sleeps until its deadline, one that ends late (an overrun) does not
sleep, and the next deadlines stay where they were, so that lateness never
accumulates into drift. The master (cosim/engine/master.py) runs one step per
chunk when paced and calls the pacer after each, once its row is written.
"""
from __future__ import annotations

import math
import time

from qauv.errors import ConfigurationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import TypedDict

    class PacingStatistics(TypedDict):
        """What Pacer.statistics gives (the types of its dict)."""

        factor: float
        steps: int
        mean_lateness_s: float
        worst_lateness_s: float
        overruns: int
        achieved_factor: float | None


class Pacer:
    """Holds a run to `factor` times real time (2.0: twice as fast as the wall clock) and measures how well.

    Parameters
    ----------
    factor : float
        Simulated seconds per wall-clock second (> 0).
    clock, sleep : callable, optional
        The monotonic clock (s) and the sleep (s) it uses (time.monotonic, time.sleep).
    """

    def __init__(self, factor: float = 1.0, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], object] = time.sleep) -> None:
        if not (isinstance(factor, (int, float)) and math.isfinite(factor) and factor > 0):
            raise ConfigurationError(f"realtime factor = {factor!r}: expected a number > 0")
        self.factor, self.clock, self.sleep = float(factor), clock, sleep
        self.origin: float | None = None
        self.h = 0.0
        self.steps = self.overruns = 0
        self.total_lateness = self.worst_lateness = 0.0
        self.ended: float | None = None

    def start(self, h: float) -> Callable[[int], None]:
        """Take the origin now; return wait(k), to call once step k - 1 is done (k = 1, 2, ...).

        Parameters
        ----------
        h : float
            The communication step (s).

        Returns
        -------
        callable
            wait(k): sleeps until deadline k (origin + k h / factor) unless it has passed (an overrun), and
            records the lateness: the wall-clock time after the deadline at which it returns (s).
        """
        self.origin = self.ended = self.clock()
        self.h = h
        slot = h / self.factor

        def wait(k: int) -> None:
            assert self.origin is not None  # taken above
            deadline = self.origin + k * slot
            now = self.clock()
            if now < deadline:
                self.sleep(deadline - now)
                now = self.clock()
            else:
                self.overruns += 1
            late = max(0.0, now - deadline)
            self.steps += 1
            self.total_lateness += late
            self.worst_lateness = max(self.worst_lateness, late)
            self.ended = now
        return wait

    def statistics(self) -> PacingStatistics:
        """The pacing statistics for run.json.

        Returns
        -------
        dict
            factor asked, steps paced, mean and worst lateness of a step (s), overruns (steps that ended
            after their deadline) and the achieved real-time factor (simulated s per wall-clock s).
        """
        wall = (self.ended - self.origin) if self.origin is not None and self.ended is not None else 0.0
        simulated = self.steps * self.h
        return {"factor": self.factor, "steps": self.steps,
                "mean_lateness_s": self.total_lateness / self.steps if self.steps else 0.0,
                "worst_lateness_s": self.worst_lateness, "overruns": self.overruns,
                "achieved_factor": simulated / wall if wall > 0 else None}


def summary(statistics: PacingStatistics) -> str:
    """One line of the pacing statistics (`Pacer.statistics`) for the run's summary.

    Parameters
    ----------
    statistics : dict

    Returns
    -------
    str
    """
    achieved = statistics["achieved_factor"]
    return (f"real time x{statistics['factor']:g}: achieved x{achieved:.4f}" if achieved else
            f"real time x{statistics['factor']:g}: no step paced") + (
        f", lateness mean {1e3 * statistics['mean_lateness_s']:.3f} ms, worst "
        f"{1e3 * statistics['worst_lateness_s']:.3f} ms, {statistics['overruns']} of {statistics['steps']} steps "
        "overran")
