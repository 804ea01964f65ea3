"""`qauv run --mcap`: DIR/run.mcap, the run as a ROS 2 recording (docs/ros2.md), written beside the simulation.

`McapSink` is an observer of the master (qauv.cosim.engine.master.Master.run):
it starts the writer process (qauv.studies.ros2.writer.main, a fork of the
master's process where it has one thread) and feeds it the run's row blocks through a pipe,
as result.csv's writer is fed (qauv.cosim.engine.result_writers.SinkProcess).
The input ends, and the file is finished, at the stop time, on an FMU's
failure and on Ctrl-C. The run's run.json content, as at its start, is the
MCAP metadata record `qauv.run`.

Rates: every `every`-th row of the run (1: every communication point); the
markers at most every `MARKER_PERIOD` s of qauv.studies.ros2.writer.
"""
from __future__ import annotations

import json
from typing import TYPE_CHECKING

import numpy as np

from qauv.controller.gains import ControllerGains
from qauv.cosim.engine.result_writers import SinkProcess
from qauv.errors import ConfigurationError
from qauv.studies.ros2 import SETUP
from qauv.studies.scenario import scenario_reference

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence
    from pathlib import Path

    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.row_sinks import RunColumns


def rows_between(step: float, rate: float | None) -> int:
    """How many rows of a run of communication step `step` (s) lie between two recorded ones at `rate` (Hz; None:
    every row)."""
    if rate is None:
        return 1
    if not (np.isfinite(rate) and rate > 0):
        raise ConfigurationError(f"--mcap-rate {rate!r}: expected a rate in Hz > 0")
    return max(1, int(round(1.0 / (rate * step))))


def vehicle_geometry(plan: Plan) -> dict[str, float] | None:
    """{x0, y0, alpha, F_max, delta} of the plan's instances `plant` (and `controller`: delta), or None without a
    plant; lengths in m, alpha in rad, F_max in N."""
    names = [i.name for i in plan.instances]
    if "plant" not in names:
        return None
    plant, needed = plan.instance("plant"), ("x0", "y0", "alpha", "F_max")
    if not all(n in plant.variables for n in needed):
        return None
    geometry = {n: float(plant.parameter_value(n)) for n in needed}
    controller = plan.instance("controller") if "controller" in names else None
    geometry["delta"] = float(controller.parameter_value("delta")) if controller is not None and \
        "delta" in controller.variables else ControllerGains().delta
    return geometry


def reference_path(plan: Plan, period: float = 1.0) -> list[tuple[float, ...]]:
    """[(x, y, z)] in NED (m): the scenario's reference trajectory every `period` s of the plan's run, or [] when the
    system has none that the study knows (qauv.studies.scenario.scenario_reference)."""
    try:
        reference = scenario_reference(plan)
    except ConfigurationError:  # an external reference, or a reference parameter of another type
        return []
    times = np.arange(plan.start_time, plan.stop_time + period / 2, period)
    return [tuple(float(v) for v in reference(t)[:3]) for t in times]


class McapSink:
    """An observer factory of Master.run that writes `path` (run.mcap): sink(columns) starts the writer process.

    Parameters
    ----------
    path : pathlib.Path
        The MCAP file.
    every : int
        Record every `every`-th row (rows_between).
    vehicle : dict or None
        vehicle_geometry(plan): the thruster frames and markers need it.
    path_points : list
        reference_path(plan): /qauv/path.
    """

    def __init__(self, path: Path, every: int = 1, vehicle: dict[str, float] | None = None,
                 path_points: Iterable[Sequence[float]] = ()) -> None:
        self.path, self.every, self.vehicle, self.path_points = path, every, vehicle, list(path_points)

    def __call__(self, columns: RunColumns) -> SinkProcess:
        from qauv.studies.ros2 import writer  # inside: it needs the ros2 extra, which --mcap checks first

        self.path.parent.mkdir(parents=True, exist_ok=True)
        setup = json.dumps({"names": list(columns.names), "info": columns.info, "every": self.every,
                            "vehicle": self.vehicle, "path": self.path_points,
                            "step": columns.info.get("step")}).encode()
        return SinkProcess(writer.main, [str(self.path)], self.path, SETUP.pack(len(setup)) + setup)
