"""One case of a sweep: the system, then its metrics, or its failure as one line.

Cases run in the worker's case process (qauv.studies.campaigns.case_process): an FMU's failure there is a
SimulationError, its row; a crash ends only that process.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.studies.campaigns.case_process import one_line
from qauv.studies.metrics import case_metrics
from qauv.studies.scenario import scenario_reference, thrust_limits

if TYPE_CHECKING:
    from qauv.cosim.engine.extracted import ExtractedFMUs
    from qauv.cosim.engine.instance_pool import InstancePool
    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.system import System
    from qauv.studies.ros2.recording import McapSink


def run_case(system: System, out: str | Path | None, t_steady: float, fmus: ExtractedFMUs | None = None,
             instances: InstancePool | None = None, mcap: bool = False,
             progress: Callable[[float], object] | None = None) -> dict[str, Any]:
    """Run `system` and compute its metrics: {"status": ..., metrics} (metrics only when it ran to the end).

    The metrics come from the plant's outputs and the scenario's reference
    (qauv.studies.metrics), whatever the controller outputs besides F1..F4.

    out: the folder of its result.csv and run.json, or None to keep the rows in
    memory only (no files, no writer process). fmus: an ExtractedFMUs that
    reads and extracts each FMU once for every case it serves, or None to do
    both for this case alone. instances: an InstancePool (qauv.cosim.engine.instance_pool) that keeps the
    FMUs' instances of `fmus` from case to case, reset between them, or None. mcap: also write out/run.mcap,
    the case's ROS 2 recording at every step (qauv.studies.ros2.recording; needs `out`). progress:
    progress(fraction of the steps done) after each chunk of steps.
    """
    try:
        models, folders = fmus.prepare(system) if fmus else ({}, {})
        plan = make_plan(system, models)
        run = Master(plan).run(None if out is None else Path(out) / "result.csv", progress, unpacked=folders,
                               observers=_recording(plan, out) if mcap and out is not None else (), pool=instances)
        result = run.result if out is None else read_result(Path(out) / "result.csv")
        F_min, F_max = thrust_limits(plan)
        return {"status": "ok", **case_metrics(result, t_steady, F_min, F_max, scenario_reference(plan))}
    except Exception as error:  # a case's failure of any kind is its row, not the end of the sweep
        return {"status": one_line(error)}


def _recording(plan: Plan, out: str | Path) -> list[McapSink]:
    """The master's observers that write a case's run.mcap in the folder `out`."""
    from qauv.studies.ros2.recording import (  # inside: it needs mcap, of the optional ros2 extra
        McapSink,
        reference_path,
        vehicle_geometry,
    )

    return [McapSink(Path(out) / "run.mcap", 1, vehicle_geometry(plan), reference_path(plan))]
