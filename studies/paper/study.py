"""The paper's Section 5 campaign: the runs behind Figs. 6-12, their figures, summary.csv and validation.md.

Every run is the paper's closed loop (cosim.scenario) with some controller
parameters changed. The runs go to DIR/runs/<name>/result.csv, in parallel
processes; the figures to DIR/fig*.png; DIR/summary.csv has one row per run,
DIR/run.json beside it the campaign's facts (cosim.engine.provenance);
DIR/validation.md compares them with the paper's Table 2 and claims
(qauv.studies.paper.validation).
"""
from __future__ import annotations

import csv
import os
import sys
from collections.abc import Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.provenance import provenance
from qauv.cosim.engine.results import read_result, write_run_info
from qauv.studies.paper.cases import BASE, CASES, DELTA, NO_ANTIWINDUP, RATES, TYPES
from qauv.studies.paper.validation import write_validation
from qauv.studies.scenario import fmu_folder, paper_system, thrust_limits
from qauv.studies.tracking import tracking

if TYPE_CHECKING:
    from qauv.cosim.engine.results import Result
    from qauv.studies.paper.cases import Case

#: Controller parameters that summary.csv lists for every run.
SUMMARY_PARAMETERS = ("controller_type", "ref_omega", "delta", "use_signum", "use_antiwindup")


STARTUP = 20.0  # s shown in Fig. 12: the start-up, where the thrusters saturate
ERRORS_WINDOW = 60.0  # s shown beside each panel of Fig. 7: the transient, where the types differ


def run_campaign(out: str | Path, stop_time: float = 600.0, jobs: int | None = None,
                 fmu_dir: str | Path | None = None) -> list[Path]:
    """Run every case (`jobs` processes, default: one per core, at most 2); write figures, summary.csv with run.json
    beside it, validation.md.

    Returns the paths written, validation.md last. A failing run raises its SimulationError after the others finish.
    """
    out = Path(out)
    jobs = jobs or min(2, os.cpu_count() or 1)
    fmu_dir = fmu_folder(fmu_dir).resolve()  # named to the case processes, which see no --fmu-dir of this one
    system = paper_system(fmu_dir=fmu_dir)
    facts = provenance({c.name: c.fmu for c in system.components}, system="the paper's Section 5 campaign")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(run_case, case, out / "runs" / case.name, stop_time, fmu_dir, facts.get("command"))
                   for case in CASES]
        rows = [f.result() for f in futures]
    results = {case.name: read_result(out / "runs" / case.name / "result.csv") for case in CASES}
    limits = thrust_limits(make_plan(system))
    summary = write_summary(out / "summary.csv", rows, results)
    return figures(results, out, limits) + [summary, write_run_info(summary, facts),
                                            write_validation(out / "validation.md", results, limits, stop_time, facts)]


def run_case(case: Case, out: str | Path, stop_time: float, fmu_dir: str | Path | None,
             command: str | None = None) -> dict[str, Any]:
    """Run one case into out/result.csv; return its summary fields (controller parameters, wall time).

    command: the command line of the campaign, for the run's run.json.
    """
    plan = make_plan(paper_system(case.controller, fmu_dir, stop_time=stop_time))
    system = f"the paper's closed loop, case {case.name} of its Section 5 campaign"
    outcome = Master(plan).run(Path(out) / "result.csv", provenance={"command": command, "system": system})
    print(f"{case.name}: {outcome.sim_time:g} s in {outcome.wall_time:.1f} s", file=sys.stderr)
    controller = plan.instance("controller")
    return {"run": case.name, **{n: controller.parameter_value(n) for n in SUMMARY_PARAMETERS},
            "wall_time": outcome.wall_time}


def figures(results: Mapping[str, Result], out: Path, limits: tuple[float, float]) -> list[Path]:
    """Figs. 6-12 from the results by case name; their paths."""
    from qauv.studies.figures import plots  # inside: matplotlib loads only to draw, not in the run_case processes

    def runs(cases: Iterable[Case]) -> list[tuple[str, Result]]:
        return [(c.label, results[c.name]) for c in cases]

    types = runs(TYPES)
    return [plots.path_figure(types, out / "fig6_path.png"),
            plots.errors_figure(types, out / "fig7_errors.png", window=ERRORS_WINDOW),
            plots.attitude_figure(types, out / "fig8_attitude.png",
                                  pitch_runs=runs(RATES) + [("0.01π rad/s", results[BASE.name])]),
            plots.velocities_figure(types, out / "fig9_velocities.png"),
            plots.thrusts_figure(types, out / "fig10_thrusts.png", limits),
            plots.yaw_figure([("δ = 0.1", results[BASE.name])] + runs(DELTA), out / "fig11_yaw.png"),
            plots.thrusts_figure([("with anti-windup", results[BASE.name])] + runs([NO_ANTIWINDUP]),
                                 out / "fig12_antiwindup.png", limits, norm_panel=False, window=STARTUP)]


def write_summary(path: Path, rows: Iterable[Mapping[str, Any]], results: Mapping[str, Result]) -> Path:
    """summary.csv: per run its parameters, max |e_x|, |e_y|, |e_z| (m) over the run and after the transient."""
    header = (["run", *SUMMARY_PARAMETERS] + [f"max_abs_e_{a}" for a in "xyz"]
              + [f"max_abs_e_{a}_after_transient" for a in "xyz"] + ["steady_error", "transient_end", "wall_time"])
    with open(path, "w", newline="") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(header)
        for row in rows:
            t = tracking(results[row["run"]])
            writer.writerow([row["run"], *(row[n] for n in SUMMARY_PARAMETERS), *t.max_error, *t.max_error_after,
                             t.steady_error, t.transient_end, f"{row['wall_time']:.2f}"])
    return path
