"""What `qauv run` writes beside result.csv and run.json for this package (PaperReport, imported by
qauv.studies.run.outputs once the figure worker has started): the figures and one summary line of tracking errors
and speed, run.mcap (--mcap) and the animation (--animate)."""
from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

from qauv.cosim.engine.results import MissingColumn, Result, last_row, read_result
from qauv.errors import ConfigurationError
from qauv.fmus.slaves.qauv_bridge import COUNTERS
from qauv.studies.figures.data import FigureData, run_figure_data
from qauv.studies.ros2.recording import McapSink, reference_path, rows_between, vehicle_geometry
from qauv.studies.scenario import (
    CONTROLLER_INTERFACE,
    PLANT_INTERFACE,
    interface_mismatch,
    scenario_reference,
    thrust_limits,
)
from qauv.studies.tracking import Reference, TrackingSummary, tracking

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping
    from pathlib import Path

    from qauv.cosim.engine.master import Run
    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.row_sinks import RowWriter, RunColumns
    from qauv.studies.figures.worker import FigureWorker

#: Every figure `qauv run` may draw into its folder (qauv.studies.figures.plots.run_figures).
FIGURES = ("path.png", "errors.png", "attitude.png", "velocities.png", "thrusts.png", "current.png",
           "navigation.png")


def remove_figures(out: Path) -> None:
    """Remove the figures an earlier run drew into the folder `out`, so that none outlives the run it shows.

    Parameters
    ----------
    out : pathlib.Path
        The run's folder.
    """
    for name in FIGURES:
        (out / name).unlink(missing_ok=True)


class Observations:
    """What a run's report needs, gathered from every row as the run goes: the figures' decimated data
    (figure_data.FigureData) and, with our controller, the tracking summary (tracking.TrackingSummary).

    `factories()` are the observers to give Master.run; after the run, `figures` and `summary` hold them.
    """

    def __init__(self, plan: Plan) -> None:
        self.plan = plan
        self.figures: FigureData | None = None
        self.summary: TrackingSummary | None = None

    def factories(self) -> list[Callable[[RunColumns], RowWriter]]:
        """The observer factories f(columns) for Master.run(..., observers=...) (row_sinks.RunColumns)."""
        figure_data = run_figure_data(self.plan.n_steps + 1)

        def figures(columns: RunColumns) -> RowWriter:
            self.figures = figure_data(columns)
            return self.figures

        def summary(columns: RunColumns) -> RowWriter:
            self.summary = TrackingSummary(columns.names, columns.units, self.plan.start_time, self.plan.stop_time,
                                           reference=estimated_reference(self.plan))
            return self.summary

        ours = not interface_mismatch(self.plan, "controller", CONTROLLER_INTERFACE, "the QAUV controller")
        return [figures] + ([summary] if ours else [])


class PaperReport:
    """What draws and records for `qauv run` (qauv.studies.run.outputs.PaperOutputs, which starts the figure worker):
    the report (its observers of every row, Observations, so that no row is kept in memory for it; then `report`),
    run.mcap (--mcap) and the animation (--animate).

    Parameters
    ----------
    chosen : dict
        The outputs asked for (qauv.studies.commands.run.options): mcap, mcap_rate (Hz or None), animate,
        animate_speed (simulated s per s of film), animate_fps (frames per s).
    """

    def __init__(self, chosen: Mapping[str, Any]) -> None:
        self.chosen = chosen
        self.observed: Observations | None = None
        self.vehicle: dict[str, float] | None = None

    def clear(self, out: Path) -> None:
        """Remove the figures an earlier run drew into `out` (remove_figures)."""
        remove_figures(out)

    def observers(self, plan: Plan, out: Path) -> list[Callable[[RunColumns], RowWriter]]:
        """The ROS 2 recording's (--mcap) and the report's observers; ConfigurationError for --animate without our
        plant."""
        chosen = self.chosen
        self.vehicle = vehicle_geometry(plan)
        if chosen["animate"] and self.vehicle is None:
            raise ConfigurationError("--animate: the system has no instance plant with the QAUV plant's parameters "
                                     "(x0, y0, alpha, F_max)")
        recording = [McapSink(out / "run.mcap", rows_between(plan.step, chosen["mcap_rate"]), self.vehicle,
                              reference_path(plan))] if chosen["mcap"] else []
        self.observed = Observations(plan)
        return [*recording, *self.observed.factories()]

    def after(self, plan: Plan, outcome: Run, out: Path, worker: FigureWorker | None) -> None:
        """The figures (drawn by `worker` when it can) and the summary line (`report`), then the animation."""
        report(plan, outcome, out, worker, self.observed)
        chosen = self.chosen
        if chosen["mcap"]:
            print(f"wrote {out / 'run.mcap'}")
        if chosen["animate"] and self.vehicle is not None:
            from qauv.studies.figures.animation import animate  # inside: matplotlib, only when --animate asks

            # the rows, where the run kept none (its report observed them as they came): result.csv read back
            result = outcome.result if outcome.result is not None else read_result(outcome.path)
            for path in animate(result, out, self.vehicle, chosen["animate_speed"], chosen["animate_fps"]):
                print(f"wrote {path}")


def report(plan: Plan, outcome: Run, out: Path, worker: FigureWorker | None = None,
           observed: Observations | None = None) -> None:
    """Write the run's figures into `out` and print the summary line; skip what the system or the result cannot give.

    Figures need our plant (instance `plant` with its interface): with our
    controller (instance `controller` with its interface) all of them, with any
    other controller those drawn from the plant's outputs alone (velocities,
    thrusts, current); the tracking summary needs our controller.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
        The system that ran.
    outcome : qauv.cosim.engine.master.Run
        What the master returned (result path, simulated and wall time, and the rows when it kept them).
    out : pathlib.Path
        The folder for the figures.
    worker : qauv.studies.figures.worker.FigureWorker, optional
        Draws the figures; without one, or when it fails, they are drawn here.
    observed : Observations, optional
        What the run gathered: the figures are then drawn from its decimated data and the summary taken
        from every row, instead of from the result (outcome's rows, else result.csv read back).
    """
    if observed is not None and observed.figures is not None:
        result = observed.figures
    else:
        result = read_result(outcome.path) if outcome.result is None else outcome.result
    controller = interface_mismatch(plan, "controller", CONTROLLER_INTERFACE, "the QAUV controller")
    plant = interface_mismatch(plan, "plant", PLANT_INTERFACE, "the QAUV plant")
    if plant:
        print(f"figures skipped: {plant}", file=sys.stderr)
    else:
        _draw(worker, result, out, thrust_limits(plan), controller)
    parts = [f"{outcome.sim_time:g} s simulated in {outcome.wall_time:.2f} s wall, "
             f"real-time factor {outcome.sim_time / outcome.wall_time:.1f}"]
    if controller:
        print(f"tracking errors skipped: {controller}", file=sys.stderr)
    else:
        t = observed.summary.tracking() if observed is not None and observed.summary is not None else \
            tracking(result if isinstance(result, Result) else read_result(outcome.path),
                     reference=estimated_reference(plan))
        (ex, ey, ez), start = t.max_error, t.transient_end
        parts.insert(0, f"max |e_x| {ex:.3f} m, |e_y| {ey:.3f} m, |e_z| {ez:.3f} m; steady-state error "
                        f"{t.steady_error:.3f} m (mean |e| after t = {start:g} s)")
        if t.true_steady_error is not None:
            parts.insert(1, f"the controller's errors are against its estimate: the plant's own steady-state error "
                            f"{t.true_steady_error:.3f} m")
    print("; ".join(parts))
    for line in bridge_lines(plan, _last_values(outcome, result)):
        print(line)


def estimated_reference(plan: Plan) -> Reference | None:
    """The scenario's reference trajectory where the controller reads an estimate; else None.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
        The system that runs: a trajectory is returned where it has an instance `navigation` (the
        sensing loop) and the reference is the scenario's own (not the external one).
    """
    if "navigation" not in {i.name for i in plan.instances}:
        return None
    try:
        return scenario_reference(plan)
    except ConfigurationError:  # an external reference: no trajectory to measure against
        return None


def _last_values(outcome: Run, result: Result | FigureData) -> Mapping[str, float | str]:
    """{column: value} of the run's last row: from the rows in memory, else from the end of result.csv (a report
    drawn from decimated data keeps no row)."""
    if isinstance(result, Result):
        return {name: result[name][-1] for name in result.names}
    return last_row(outcome.path)


def bridge_lines(plan: Plan, last: Mapping[str, float | str]) -> list[str]:
    """One line per QAUVBridge instance: its requests applied and missed and the datagrams it refused, by why
    (the counters of its last row; docs/hardware-in-the-loop.md §3); no line for one whose counters are not
    recorded.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
    last : dict
        {column: value} of the run's last row.

    Returns
    -------
    list of str
    """
    bridges = [i for i in plan.instances if i.model.modelName == "QAUVBridge"]
    if not bridges:
        return []
    lines = []
    for instance in bridges:
        columns = {n: f"{instance.name}.{n}" for n in COUNTERS}
        if not set(columns.values()) <= set(last):
            continue
        counts = {n: int(last[c]) for n, c in columns.items()}
        refused = ", ".join(f"{counts[n]} {n.replace('_', ' ')}" for n in COUNTERS if n not in ("applied", "missed"))
        held = "the last command held" if instance.parameter_value("hold_last") else "zero thrust"
        lines.append(f"bridge {instance.name}: {counts['applied']} of {counts['applied'] + counts['missed']} requests "
                     f"answered in time, {counts['missed']} missed ({held}); refused: {refused}")
    return lines


def _draw(worker, result, out, limits, controller):
    """Draw the figures and name them; those of the controller's outputs only with our controller (`controller`
    empty, else why it is not ours)."""
    try:
        paths = _figures(worker, result, out, limits, bool(controller))
    except MissingColumn as error:
        print(f"figures skipped: {error}", file=sys.stderr)
        return
    for path in paths:
        print(f"wrote {path}")
    if controller:
        print(f"figures of the controller's outputs skipped: {controller}", file=sys.stderr)


def _figures(worker, result, out, limits, plant_only):
    """The figures of plots.run_figures, drawn by `worker` when it can, else here."""
    paths = worker.figures(result, out, limits, plant_only) if worker is not None else None
    if paths is None:
        from qauv.studies.figures.plots import run_figures  # inside: matplotlib: here only when the worker cannot draw

        paths = run_figures(result, out, limits, plant_only)
    return paths
