"""`qauv limit`'s table and figure: the peak thrust of the spiral's quasi-steady trims against the current speed.

The trims are `qauv.plant.limit`'s (docs/model.md §12). Writes DIR/limit.csv
(speed in m/s, peak_thrust_zero_roll and peak_thrust_free_roll in N) and
DIR/limit.png.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass
from typing import TYPE_CHECKING

from matplotlib.figure import Figure

from qauv.plant import Vehicle
from qauv.plant.limit import SPIRAL, largest_circle, limit_speed, peak_thrust
from qauv.studies.figures.file import save_figure

if TYPE_CHECKING:
    from collections.abc import Iterable
    from pathlib import Path

    from matplotlib.axes import Axes


COLUMNS = ("speed", "peak_thrust_zero_roll", "peak_thrust_free_roll")


@dataclass(frozen=True)
class Limit:
    """Peak thrusts (N) at the speeds (m/s), V* with roll held at zero and free (m/s or None), F_max (N), and the
    radius (m) of the largest helix of the spiral's angular rate and dive the vehicle holds in still water with
    roll held at zero and free (`plant.limit.largest_circle`: the spiral's own radius when it holds the spiral,
    None when not even half of it)."""

    speeds: tuple[float, ...]
    zero_roll: tuple[float, ...]
    free_roll: tuple[float, ...]
    v_star_zero_roll: float | None
    v_star_free_roll: float | None
    F_max: float
    largest_zero_roll: float | None
    largest_free_roll: float | None


def compute_limit(speeds: Iterable[float], vehicle: Vehicle | None = None) -> Limit:
    """The Limit of a vehicle (default: the paper's) on the paper's spiral at the current speeds `speeds` (m/s)."""
    vehicle = vehicle or Vehicle()
    speeds = tuple(sorted(speeds))
    return Limit(speeds, tuple(peak_thrust(v, vehicle=vehicle) for v in speeds),
                 tuple(peak_thrust(v, free_roll=True, vehicle=vehicle) for v in speeds),
                 limit_speed(vehicle=vehicle), limit_speed(free_roll=True, vehicle=vehicle), vehicle.F_max,
                 largest_circle(vehicle=vehicle), largest_circle(free_roll=True, vehicle=vehicle))


def write_csv(limit: Limit, path: Path) -> Path:
    """Write the table; return path."""
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        writer.writerows(zip(limit.speeds, limit.zero_roll, limit.free_roll))
    return path


def summary(limit: Limit) -> str:
    """V* in one line each, for the terminal; where still water already needs more than F_max, the largest helix
    the vehicle holds instead."""
    radius, lines = SPIRAL[0], []
    for label, v, r in (("roll held at zero", limit.v_star_zero_roll, limit.largest_zero_roll),
                        ("roll free", limit.v_star_free_roll, limit.largest_free_roll)):
        if r is not None and r >= radius:
            found = f"{v:.3f} m/s, where the trim first needs more than {limit.F_max:g} N" if v is not None else \
                "none within 0-0.5 m/s"
        elif r is None:
            found = (f"none: still water already needs more than {limit.F_max:g} N, and so does every helix of the "
                     f"spiral's angular rate and dive of radius {radius / 2:g}-{radius:g} m")
        else:
            found = (f"none: still water already needs more than {limit.F_max:g} N; the largest helix of the "
                     f"spiral's angular rate and dive that does not has radius {r:.3f} m, {radius - r:.3f} m inside "
                     f"the spiral")
        lines.append(f"V* ({label}): {found}")
    return "\n".join(lines)


def draw(limit: Limit, path: Path, ax: Axes | None = None) -> Path:
    """limit.png: both peak thrusts against the speed, F_max and V*; or draw into `ax`."""
    fig = None
    if ax is None:
        fig = Figure(figsize=(6.4, 4.0))
        ax = fig.subplots()
    ax.plot(limit.speeds, limit.zero_roll, "o-", label="roll held at zero")
    ax.plot(limit.speeds, limit.free_roll, "s-", label="roll free (min max |F_i|)")
    ax.axhline(limit.F_max, color="k", lw=0.8, ls="--", label=f"F_max = {limit.F_max:g} N")
    for v, style in ((limit.v_star_zero_roll, "C0"), (limit.v_star_free_roll, "C1")):
        if v is not None:
            ax.axvline(v, color=style, lw=0.8, ls=":")
    ax.set_xlabel("current speed (m/s)")
    ax.set_ylabel("peak |F_i| of the trim over a revolution (N)")
    ax.set_title("Quasi-steady trims on the paper's spiral")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    if fig is not None:
        fig.tight_layout()
        save_figure(fig, path, 120)
    return path
