"""What `qauv run` shows after a run: the figures and one summary line of tracking errors and speed."""
import sys

from qauv.cosim.engine.results import MissingColumn, Result, last_row, read_result
from qauv.studies.scenario import CONTROLLER_INTERFACE, PLANT_INTERFACE, interface_mismatch, thrust_limits
from qauv.studies.tracking import TrackingSummary, tracking

#: Every figure `qauv run` may draw into its folder (qauv.studies.figures.plots.run_figures).
FIGURES = ("path.png", "errors.png", "attitude.png", "velocities.png", "thrusts.png", "current.png",
           "navigation.png")


def remove_figures(out):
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

    def __init__(self, plan):
        self.plan = plan
        self.figures = self.summary = None

    def factories(self):
        """The observer factories f(columns) for Master.run(..., observers=...) (row_sinks.RunColumns)."""
        from qauv.studies.figures.data import run_figure_data

        figure_data = run_figure_data(self.plan.n_steps + 1)

        def figures(columns):
            self.figures = figure_data(columns)
            return self.figures

        def summary(columns):
            self.summary = TrackingSummary(columns.names, columns.units, self.plan.start_time, self.plan.stop_time)
            return self.summary

        ours = not interface_mismatch(self.plan, "controller", CONTROLLER_INTERFACE, "the QAUV controller")
        return [figures] + ([summary] if ours else [])


def report(plan, outcome, out, worker=None, observed=None):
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
            tracking(result)
        (ex, ey, ez), start = t.max_error, t.transient_end
        parts.insert(0, f"max |e_x| {ex:.3f} m, |e_y| {ey:.3f} m, |e_z| {ez:.3f} m; steady-state error "
                        f"{t.steady_error:.3f} m (mean |e| after t = {start:g} s)")
    print("; ".join(parts))
    for line in bridge_lines(plan, _last_values(outcome, result)):
        print(line)


def _last_values(outcome, result):
    """{column: value} of the run's last row: from the rows in memory, else from the end of result.csv (a report
    drawn from decimated data keeps no row)."""
    if isinstance(result, Result):
        return {name: result[name][-1] for name in result.names}
    return last_row(outcome.path)


def bridge_lines(plan, last):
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
    from qauv.fmus.slaves.qauv_bridge import COUNTERS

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
        from qauv.studies.figures.plots import run_figures

        paths = run_figures(result, out, limits, plant_only)
    return paths
