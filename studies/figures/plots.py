"""Figures of closed-loop results as PNG (matplotlib), for `qauv run` and the paper's Figs. 6-12.

Each figure function takes `runs`, a list of (label, Result) drawn one line per
run, and the path to write; the columns are those of the paper's system
(instances `plant` and `controller`, and `ocean` when there is a current). NED: z
is depth, drawn downwards. A run may also be the decimated data of
qauv.studies.figures.data (what `qauv run` draws): the series over time are
taken by key (qauv.studies.figures.data.xy).
"""
from __future__ import annotations

import io
import itertools
import os
import sys
from typing import TYPE_CHECKING, overload

import numpy as np
from matplotlib.figure import Figure

from qauv.studies.figures.data import FigureData, xy
from qauv.studies.figures.file import save_figure
from qauv.studies.figures.series import ATTITUDE as _STATES
from qauv.studies.figures.series import CURRENT as _CURRENT
from qauv.studies.figures.series import NAVIGATED as _NAVIGATED
from qauv.studies.figures.series import THRUSTS as _THRUSTS
from qauv.studies.figures.series import VELOCITIES as _VELOCITIES

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from pathlib import Path

    from matplotlib.axes import Axes
    from numpy.typing import NDArray

    from qauv.cosim.engine.results import Result

    #: The runs a figure draws, one line each: (label, a whole Result or the decimated data of a run).
    Runs = Sequence[tuple[str, Result | FigureData]]


_DPI = 110
_STYLES = ("-", "--", ":", "-.")


def path_figure(runs: Runs, path: Path) -> Path:
    """3-D path of each run and the reference (Fig. 6)."""
    fig = Figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    reference = runs[0][1]
    ax.plot(reference["controller.x_ref"], reference["controller.y_ref"], reference["controller.z_ref"],
            "k--", lw=1, label="reference")
    for label, r in runs:
        ax.plot(r["plant.x"], r["plant.y"], r["plant.z"], lw=1, label=label)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m, down)")
    ax.invert_zaxis()
    ax.legend()
    return _save(fig, path)


def errors_figure(runs: Runs, path: Path, window: float | None = None) -> Path:
    """Position errors x - x_d, y - y_d, z - z_d and |z1| (Fig. 7).

    window: beside each panel the same over the first `window` seconds, where runs differ most.
    """
    panels = [(f"{axis}_e (m)", f"controller.e_{axis}") for axis in "xyz"]
    panels.append(("|z1| (m)", "|z1|"))
    if not window:
        return _time_panels(runs, panels, path, ncols=2)
    fig, axes = _time_panels(runs, [p for p in panels for _ in range(2)], None, ncols=2)
    start = xy(runs[0][1], panels[0][1])[0][0]
    for ax in axes[1::2]:
        shown = np.concatenate([line.get_ydata()[line.get_xdata() <= start + window] for line in ax.get_lines()])
        pad = 0.05 * (shown.max() - shown.min()) or 1e-3
        ax.set(xlim=(start, start + window), ylim=(shown.min() - pad, shown.max() + pad))
        ax.set_title(f"the first {window:g} s", fontsize=8)
    return _save(fig, path)


def attitude_figure(runs: Runs, path: Path, pitch_runs: Runs | None = None) -> Path:
    """Roll, pitch, yaw (reference heading dashed) (Fig. 8a-c); with pitch_runs also (d) their pitch."""
    panels = [(f"{name} ({unit})", f"plant.{name}") for name, unit in _STATES]
    fig, axes = _time_panels(runs, panels, None, ncols=2, n_panels=4 if pitch_runs else 3)
    axes[2].plot(*xy(runs[0][1], "controller.psi_ref"), "k--", lw=0.8, label="psi_ref")
    axes[2].legend(fontsize=7)
    if pitch_runs:
        _lines(axes[3], pitch_runs, "plant.theta", "theta (rad)")
    return _save(fig, path)


def velocities_figure(runs: Runs, path: Path) -> Path:
    """u, v, w, p, q, r (Fig. 9)."""
    return _time_panels(runs, [(f"{n} ({u})", f"plant.{n}") for n, u in _VELOCITIES], path, ncols=2)


def thrusts_figure(runs: Runs, path: Path, limits: tuple[float, float], norm_panel: bool = True,
                   window: float | None = None) -> Path:
    """Applied thrusts F1..F4 of each run in its own panel with the limits (N), and |F| of all runs (Fig. 10, 12).

    window: show only the first `window` seconds (the start-up, where thrust saturates).
    """
    n = len(runs) + (1 if norm_panel else 0)
    fig, axes = _grid(n, ncols=2 if n > 1 else 1)
    for ax, (label, r) in zip(axes, runs):
        for i, name in enumerate(_THRUSTS, start=1):
            ax.plot(*xy(r, name), lw=0.8, label=f"F{i}")
        for limit, name, where in zip(limits, ("F_min", "F_max"), ("bottom", "top")):
            ax.axhline(limit, color="k", ls=":", lw=0.8)
            ax.text(0.995, limit, f"{name} = {limit:g} N", transform=ax.get_yaxis_transform(), ha="right",
                    va=where, fontsize=7)
        ax.set(title=f"applied thrust, {label}" if len(runs) > 1 else "applied thrust", xlabel="t (s)",
               ylabel="F (N)")
        if window:
            start = xy(r, _THRUSTS[0])[0][0]
            ax.set_xlim(start, start + window)
        ax.legend(fontsize=7, ncol=4)
    if norm_panel:
        _lines(axes[len(runs)], runs, "|F|", "|F| (N)")
    return _save(fig, path)


def yaw_figure(runs: Runs, path: Path) -> Path:
    """Yaw angle and yaw error psi - psi_d (Fig. 11)."""
    panels = [("psi (rad)", "plant.psi"), ("psi_e (rad)", "psi_e")]
    fig, axes = _time_panels(runs, panels, None)
    for k in range(-1, 3):
        axes[1].axhline(k * np.pi, color="k", ls=":", lw=0.6)
    return _save(fig, path)


def current_figure(runs: Runs, path: Path) -> Path:
    """The ocean current: its north, east and down components, its speed (m/s) and direction (rad)."""
    panels = [(f"{c.split('_')[-1]} (m/s)", c) for c in _CURRENT]
    panels += [("speed (m/s)", "current speed"), ("toward, from north (rad)", "current direction")]
    return _time_panels(runs, panels, path, ncols=2)


def navigation_figure(runs: Runs, path: Path) -> Path:
    """The navigation filter against the truth (`qauv run --sensing`): the true and the estimated path seen from
    above, and the filter's errors (estimate minus truth) with its ±3σ band (navigation.std_*)."""
    fig, axes = _grid(1 + len(_NAVIGATED), 2)
    plan = axes[0]
    for label, r in runs:
        plan.plot(r["plant.y"], r["plant.x"], lw=0.9, label=f"{label}: true" if len(runs) > 1 else "true")
        plan.plot(r["navigation.y"], r["navigation.x"], lw=0.9, ls="--",
                  label=f"{label}: estimated" if len(runs) > 1 else "estimated")
    plan.set(xlabel="y, east (m)", ylabel="x, north (m)", aspect="equal", adjustable="datalim")
    plan.grid(alpha=0.3)
    plan.legend(fontsize=7)
    for ax, (name, unit) in zip(axes[1:], _NAVIGATED):
        _lines(ax, runs, f"navigation error {name}", f"{name} error ({unit})")
        shown = [np.abs(line.get_ydata()).max() for line in ax.get_lines()]
        for _, r in runs:
            t, band = xy(r, f"3 sigma {name}")
            ax.fill_between(t, -band, band, color="0.5", alpha=0.25, lw=0, label="±3σ")
            shown.append(np.percentile(band, 95))  # the prior's wide start does not set the scale
        ax.set_ylim(-1.2 * max(shown), 1.2 * max(shown))
    axes[1].legend(fontsize=7)
    return _save(fig, path)


@overload
def _time_panels(runs: Runs, panels: Sequence[tuple[str, str]], path: Path, ncols: int = 1,
                 n_panels: int | None = None) -> Path: ...
@overload
def _time_panels(runs: Runs, panels: Sequence[tuple[str, str]], path: None, ncols: int = 1,
                 n_panels: int | None = None) -> tuple[Figure, NDArray[np.object_]]: ...
def _time_panels(runs: Runs, panels: Sequence[tuple[str, str]], path: Path | None, ncols: int = 1,
                 n_panels: int | None = None) -> Path | tuple[Figure, NDArray[np.object_]]:
    """One panel per (ylabel, series key of figure_series) over time; saved when path is given, else (fig, axes)."""
    fig, axes = _grid(n_panels or len(panels), ncols)
    for ax, (ylabel, values) in zip(axes, panels):
        _lines(ax, runs, values, ylabel)
    return _save(fig, path) if path else (fig, axes)


def _lines(ax: Axes, runs: Runs, key: str, ylabel: str) -> None:
    """One line per run of series `key`, each in its own colour and dash pattern (told apart where they overlap)."""
    for (label, r), style in zip(runs, itertools.cycle(_STYLES)):
        ax.plot(*xy(r, key), lw=0.9, ls=style, label=label)
    ax.set(xlabel="t (s)", ylabel=ylabel)
    ax.grid(alpha=0.3)
    if len(runs) > 1:
        ax.legend(fontsize=7)


def _grid(n: int, ncols: int) -> tuple[Figure, NDArray[np.object_]]:
    nrows = -(-n // ncols)
    width, height = 6 * ncols, 2.6 * nrows
    fig = Figure(figsize=(width, height))
    # fixed margins in inches (tick labels, axis labels, titles): a layout engine would cost a draw per figure
    gap_x, gap_y = 1.05, 0.75  # between panels
    fig.subplots_adjust(left=0.85 / width, right=1 - 0.15 / width, bottom=0.5 / height, top=1 - 0.3 / height,
                        wspace=gap_x * ncols / (width - 1.0 - gap_x * (ncols - 1)),
                        hspace=gap_y * nrows / (height - 0.8 - gap_y * (nrows - 1)))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    axes = axes.ravel()
    for ax in axes[n:]:
        ax.remove()
    return fig, axes[:n]


def _save(fig: Figure, path: Path) -> Path:
    return save_figure(fig, path, _DPI)


def warm_up() -> None:
    """Draw a small panel with text in memory: loads the font and fills matplotlib's caches once, before a job,
    so that this process and the fork that draws beside it (run_figures) both start with them (about 12 ms of
    CPU each otherwise)."""
    fig = Figure(figsize=(2, 2))
    ax = fig.add_subplot()
    ax.plot([0.0, 1.0], [0.0, 1.0], label="run")
    ax.set(xlabel="t (s)", ylabel="x (m)")
    ax.legend(fontsize=7)
    fig.savefig(io.BytesIO(), format="png", dpi=_DPI)


def run_figures(result: Result | FigureData, out_dir: Path, limits: tuple[float, float],
                plant_only: bool = False) -> list[Path]:
    """The figures of `qauv run` in out_dir: path, errors, attitude, velocities, thrusts, the current
    when the result has an instance `ocean`, and the navigation filter against the truth when it has an
    instance `navigation`; their paths. plant_only: only those drawn from the plant's
    (and the ocean's) outputs alone, for a controller other than ours: velocities, thrusts, current.

    matplotlib draws on one core: where the platform forks, this process and a fork of it draw the figures
    between them, each taking the next one from a common queue when it is free (`_take_figures`), those with
    the most panels first; if the fork fails, this process draws what it did not draw itself.
    """
    runs = [("run", result)]
    # (figure, file, its arguments after runs and path, its panels: matplotlib's cost is mostly per panel)
    figures = [] if plant_only else [(path_figure, "path.png", (), 3), (errors_figure, "errors.png", (), 4),
                                     (attitude_figure, "attitude.png", (), 3)]
    figures += [(velocities_figure, "velocities.png", (), 6), (thrusts_figure, "thrusts.png", (limits, False), 1)]
    if _CURRENT[0] in result:
        figures.append((current_figure, "current.png", (), 5))
    if "navigation.x" in result:
        figures.append((navigation_figure, "navigation.png", (), 7))
    draws = [lambda f=f, name=name, args=args: f(runs, out_dir / name, *args) for f, name, args, _ in figures]
    queue = _queue(sorted(range(len(figures)), key=lambda i: -figures[i][3]))
    child = _fork() if len(figures) > 1 else -1
    if child == 0:  # the fork: draw, then leave without running the parent's clean-up or flushing its buffers
        try:
            _take_figures(queue, draws)
        finally:
            os._exit(0 if sys.exc_info()[0] is None else 1)
    try:
        drawn = _take_figures(queue, draws)
    finally:  # also when a figure here failed: the fork is waited for, not left drawing
        os.close(queue)
        status = os.waitpid(child, 0)[1] if child > 0 else None
    if status is not None and os.waitstatus_to_exitcode(status) != 0:
        for i in sorted(set(range(len(figures))) - set(drawn)):
            draws[i]()
    return [out_dir / name for _, name, _, _ in figures]


def _fork() -> int:
    """os.fork(): 0 in the fork, its pid here; -1 where the platform cannot fork or the fork was refused."""
    try:
        return os.fork() if hasattr(os, "fork") else -1
    except OSError:  # no process to spare (a process limit, memory): this process draws everything
        return -1


def _queue(order: Sequence[int]) -> int:
    """A pipe holding the figures' indices in `order`, one byte each, its writing end closed: the reading end."""
    read_end, write_end = os.pipe()
    try:
        os.write(write_end, bytes(order))  # a few bytes: far below a pipe's capacity
    finally:
        os.close(write_end)
    return read_end


def _take_figures(queue: int, draws: Sequence[Callable[[], object]]) -> list[int]:
    """Draw the figure of each index read from the pipe `queue` until it is empty (one byte a read, so that two
    processes reading it take each index once); the indices drawn."""
    drawn = []
    while index := os.read(queue, 1):
        draws[index[0]]()
        drawn.append(index[0])
    return drawn
