"""Monte-Carlo consistency of the navigation filter: NEES and NIS over seeds against their chi-square bounds.

The sensors and the filter run along one spiral (Type 3 on the true states) for each seed
(qauv.studies.sensing.loop.filter_along); at each sampled time after `after` s the average over
the seeds of the NEES (position, n_x = 3; heading, n_x = 1) and of each sensor's NIS is compared
with the 95 % two-sided bounds of such an average (Bar-Shalom, Li and Kirubarajan 2001, §5.4).
`python -m qauv.studies.sensing.consistency [SEEDS [T [FIGURE.png]]]` prints the table of
docs/navigation.md §8 and draws its figure.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from scipy.stats import chi2

from qauv.navigation import SENSORS
from qauv.studies.in_process import closed_loop
from qauv.studies.scenario import INITIAL_STATE
from qauv.studies.sensing.loop import filter_along, nees

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence
    from os import PathLike

    from numpy.typing import NDArray


#: Each sensor's measurement dimension (the AHRS's NIS sums roll, pitch and heading).
DIMENSION = {"ahrs": 3, "dvl": 3, "depth": 1, "usbl": 3}


@dataclass(frozen=True)
class Share:
    """Of the sampled times: the share with the average within the bounds, below them and above them; the mean."""

    inside: float
    below: float
    above: float
    mean: float


def bounds(n_runs: int, n_x: int) -> tuple[float, float]:
    """The 95 % two-sided bounds of the average of n_runs chi-square(n_x) values.

    Parameters
    ----------
    n_runs, n_x : int
        How many values are averaged, and the degrees of freedom of each.
    """
    # (scipy's stubs give ppf an array; of scalars it is a numpy float64, a float)
    return chi2.ppf(0.025, n_runs * n_x) / n_runs, chi2.ppf(0.975, n_runs * n_x) / n_runs  # pyright: ignore[reportReturnType]


def monte_carlo(seeds: Iterable[int] = range(50), duration: float = 40.0, step: float = 0.01, after: float = 10.0,
                figure: str | PathLike[str] | None = None) -> dict[str, Share]:
    """{"position", "heading", *SENSORS: Share} of the filter over `seeds`.

    Parameters
    ----------
    seeds : iterable of int
        The sensors' seeds, one run each.
    duration, step, after : float
        The spiral's length, the communication step and the first sampled time, in s.
    figure : path-like, optional
        Where to draw the average NEES of the position and the heading against time with their bounds (PNG).
    """
    truth, _ = closed_loop(INITIAL_STATE, int(round(duration / step)), step)
    times = step * np.arange(len(truth))
    runs = [filter_along(times, truth, seed=seed) for seed in seeds]
    sampled = times >= after
    position, heading = (np.array(a) for a in zip(*(nees(run) for run in runs)))
    if figure is not None:
        _draw(figure, times, position.mean(axis=0), heading.mean(axis=0), len(runs))
    shares = {"position": _share(position.mean(axis=0)[sampled], [bounds(len(runs), 3)] * sampled.sum()),
              "heading": _share(heading.mean(axis=0)[sampled], [bounds(len(runs), 1)] * sampled.sum())}
    nis, taken = np.array([r.nis for r in runs]), np.array([r.taken for r in runs])
    for i, sensor in enumerate(SENSORS):
        # the times at which at least 10 seeds took a measurement: their average against that many values' bounds
        columns = [k for k in np.flatnonzero(sampled) if taken[:, k, i].sum() >= 10]
        averages = [nis[taken[:, k, i], k, i].mean() for k in columns]
        shares[sensor] = _share(np.array(averages), [bounds(taken[:, k, i].sum(), DIMENSION[sensor])
                                                     for k in columns])
    return shares


def _draw(path: str | PathLike[str], times: NDArray[np.floating], position: NDArray[np.floating],
          heading: NDArray[np.floating], n_runs: int) -> None:
    fig = Figure(figsize=(8, 5.5))  # no pyplot: no backend to choose, no figure to close
    axes = fig.subplots(2, 1, sharex=True)
    for ax, average, n_x, what in ((axes[0], position, 3, "position (n_x = 3)"), (axes[1], heading, 1,
                                                                                  "heading (n_x = 1)")):
        low, high = bounds(n_runs, n_x)
        ax.plot(times, average, lw=0.8, label=f"average NEES over {n_runs} seeds")
        ax.axhline(n_x, color="k", lw=0.8, label=f"n_x = {n_x}")
        ax.axhspan(low, high, color="C2", alpha=0.2, label="95 % bounds")
        ax.set_ylabel(f"NEES, {what}")
        ax.set_ylim(0, 2.5 * high)
        ax.legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("t (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _share(averages: NDArray[np.floating], limits: Sequence[tuple[float, float]]) -> Share:
    if not len(averages):  # too few seeds took a measurement at any time
        return Share(*(4 * (float("nan"),)))
    low, high = np.array(limits).T
    below, above = averages < low, averages > high
    return Share(float(np.mean(~below & ~above)), float(below.mean()), float(above.mean()), float(averages.mean()))


def main(argv: Sequence[str] | None = None) -> int:
    """Print the Markdown table of `monte_carlo` for SEEDS seeds (default 50) of T s (default 40); 0.

    Parameters
    ----------
    argv : list of str, optional
        [SEEDS [T [FIGURE.png]]] (default: sys.argv[1:]).
    """
    argv = sys.argv[1:] if argv is None else argv
    seeds = range(int(argv[0]) if argv else 50)
    duration = float(argv[1]) if len(argv) > 1 else 40.0
    figure = argv[2] if len(argv) > 2 else None
    print(f"{len(seeds)} seeds, {duration:g} s")
    print("| quantity | n | mean | within the bounds | below | above |\n|---|---|---|---|---|---|")
    for name, share in monte_carlo(seeds, duration, figure=figure).items():
        n = {"position": 3, "heading": 1}.get(name) or DIMENSION[name]
        kind = "NEES" if name in ("position", "heading") else "NIS"
        print(f"| {name} {kind} | {n} | {share.mean:.2f} | {share.inside:.0%} | {share.below:.0%} | "
              f"{share.above:.0%} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
