"""The paper's Section 5 campaign: the runs behind Figs. 6-12, their figures, summary.csv and validation.md.

Every run is the paper's closed loop (cosim.scenario) with some controller
parameters changed. The runs go to DIR/runs/<name>/result.csv, in parallel
processes; the figures to DIR/fig*.png; DIR/summary.csv has one row per run;
DIR/validation.md compares them with the paper's Table 2 and claims
(cosim.studies.validation).
"""
import csv
import math
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.results import read_result
from qauv.cosim.studies.scenario import FMU_DIR, paper_system, thrust_limits
from qauv.cosim.studies.tracking import tracking

#: Controller parameters that summary.csv lists for every run.
SUMMARY_PARAMETERS = ("controller_type", "ref_omega", "delta", "use_signum", "use_antiwindup")


@dataclass(frozen=True)
class Case:
    """One run: its name (folder), legend label and the controller parameters it changes."""

    name: str
    label: str
    controller: dict = field(default_factory=dict)


TYPES = [Case(f"type{k}", f"Type{k}", {"controller_type": k}) for k in (1, 2, 3)]
BASE = TYPES[2]  # Type 3, spiral at 0.01 pi rad/s, delta = 0.1, signum and anti-windup on
RATES = [Case(f"rate_{k:03d}pi", f"{k / 1000:g}π rad/s", {"ref_omega": k / 1000 * math.pi}) for k in (4, 6, 8)]
DELTA = [Case("delta_neg_signum", "δ = -0.1, with sgn(δ)", {"delta": -0.1}),
         Case("delta_neg_no_signum", "δ = -0.1, without sgn(δ)", {"delta": -0.1, "use_signum": False})]
STARTUP = 20.0  # s shown in Fig. 12: the start-up, where the thrusters saturate
ERRORS_WINDOW = 60.0  # s shown beside each panel of Fig. 7: the transient, where the types differ
NO_ANTIWINDUP = Case("no_antiwindup", "without anti-windup", {"use_antiwindup": False})
CASES = TYPES + RATES + DELTA + [NO_ANTIWINDUP]


def run_campaign(out, stop_time=600.0, jobs=None, fmu_dir=FMU_DIR):
    """Run every case (`jobs` processes, default: one per core, at most 2), write figures, summary.csv, validation.md.

    Returns the paths written, validation.md last. A failing run raises its SimulationError after the others finish.
    """
    from qauv.cosim.studies.validation import write_validation

    out = Path(out)
    jobs = jobs or min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=jobs, mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(run_case, case, out / "runs" / case.name, stop_time, fmu_dir) for case in CASES]
        rows = [f.result() for f in futures]
    results = {case.name: read_result(out / "runs" / case.name / "result.csv") for case in CASES}
    limits = thrust_limits(make_plan(paper_system(fmu_dir=fmu_dir)))
    return figures(results, out, limits) + [write_summary(out / "summary.csv", rows, results),
                                            write_validation(out / "validation.md", results, limits, stop_time)]


def run_case(case, out, stop_time, fmu_dir):
    """Run one case into out/result.csv; return its summary fields (controller parameters, wall time)."""
    plan = make_plan(paper_system(case.controller, fmu_dir, stop_time=stop_time))
    outcome = Master(plan).run(Path(out) / "result.csv")
    print(f"{case.name}: {outcome.sim_time:g} s in {outcome.wall_time:.1f} s", file=sys.stderr)
    controller = plan.instance("controller")
    return {"run": case.name, **{n: controller.parameter_value(n) for n in SUMMARY_PARAMETERS},
            "wall_time": outcome.wall_time}


def figures(results, out, limits):
    """Figs. 6-12 from the results by case name; their paths."""
    from qauv.cosim.studies import plots

    def runs(cases):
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


def write_summary(path, rows, results):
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
