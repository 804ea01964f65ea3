"""What `qauv run`'s figures draw over time, by key: result columns and the series derived from them.

Shared by the figures (qauv.studies.figures.plots, which draws them from a whole
Result or from decimated data) and the decimation itself
(qauv.studies.figures.data, in the master's process: no matplotlib here).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from qauv.studies.tracking import yaw_error

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    from numpy.typing import NDArray

    from qauv.cosim.engine.results import Result

    #: A series: a function of a Result, one value per row.
    Series = Callable[[Result], NDArray[np.float64]]

THRUSTS = tuple(f"plant.F{i}_applied" for i in range(1, 5))
CURRENT = tuple(f"ocean.current_{axis}" for axis in ("north", "east", "down"))
VELOCITIES = (("u", "m/s"), ("v", "m/s"), ("w", "m/s"), ("p", "rad/s"), ("q", "rad/s"), ("r", "rad/s"))
ATTITUDE = (("phi", "rad"), ("theta", "rad"), ("psi", "rad"))
#: The navigation filter's estimates drawn against the truth (`qauv run --sensing`): name, unit.
NAVIGATED = (("x", "m"), ("y", "m"), ("z", "m"), ("psi", "rad"), ("u", "m/s"), ("v", "m/s"))
#: The 3-D path's columns: the plant's position and the reference (and the filter's estimate, under sensing).
PATH = ("controller.x_ref", "controller.y_ref", "controller.z_ref", "plant.x", "plant.y", "plant.z",
        "navigation.x", "navigation.y", "navigation.z")


def _norm(columns: Iterable[str]) -> Series:
    return lambda r: np.linalg.norm(np.column_stack([r[c] for c in columns]), axis=1)


def _navigation_error(name: str) -> Series:
    """The filter's error in `name`, estimate minus truth (an angle's wrapped to (-pi, pi])."""
    if name == "psi":
        return lambda r: np.angle(np.exp(1j * (r["navigation.psi"] - r["plant.psi"])))
    return lambda r: r[f"navigation.{name}"] - r[f"plant.{name}"]


def _three_sigma(name: str) -> Series:
    return lambda r: 3.0 * r[f"navigation.std_{name}"]


#: Derived series: key -> function of a Result (one value per row).
SERIES: dict[str, Series] = {
    "|z1|": _norm([f"controller.z1_{i}" for i in (1, 2, 3)]),
    "|F|": _norm(THRUSTS),
    "psi_e": yaw_error,
    "current speed": _norm(CURRENT),
    "current direction": lambda r: np.unwrap(np.arctan2(r["ocean.current_east"], r["ocean.current_north"])),
    **{f"navigation error {n}": _navigation_error(n) for n, _ in NAVIGATED},
    **{f"3 sigma {n}": _three_sigma(n) for n, _ in NAVIGATED},
}
#: Series that are angles unwrapped over the whole run.
UNWRAPPED = ("current direction",)
#: Every series `qauv run`'s figures draw over time (qauv.studies.figures.plots.run_figures).
RUN_KEYS = (tuple(f"controller.e_{axis}" for axis in "xyz") + ("|z1|",)
            + tuple(f"plant.{n}" for n, _ in ATTITUDE) + ("controller.psi_ref",)
            + tuple(f"plant.{n}" for n, _ in VELOCITIES) + THRUSTS + CURRENT
            + ("current speed", "current direction")
            + tuple(f"navigation error {n}" for n, _ in NAVIGATED) + tuple(f"3 sigma {n}" for n, _ in NAVIGATED))


def function(key: str) -> Series:
    """The function of a Result that gives series `key` (a SERIES key, else the column of that name)."""
    return SERIES.get(key) or (lambda r: r[key])
