"""Benchmark: where a sweep case's time goes, in a worker's process and on a Dask cluster.

    python benchmarks/case_cost.py [--cases N] [--stop-time S] [--workers W]

Prints, with the machine's name, medians over N cases of the robustness
study `model` (the paper's closed loop, plant parameters ±20 %):
1. in one process, as CPU time (a loaded machine stretches wall times many
   times over, CPU times far less), as a worker runs a case (qauv.studies.campaigns.sweep.run_case_task,
   in memory with the metrics' columns only): building the case's system,
   reading and hashing the FMUs (ExtractedFMUs.prepare, from the second case
   on), planning, loading and instantiating the FMUs (fresh instances) against
   taking reset ones (InstancePool) and resetting them (each timed apart
   before the master run, which does it again), the master run (instances,
   initialization, the steps), and the metrics; the cases run in turn, with
   fresh instances and with a pool;
2. on a LocalCluster of W worker processes (started before the clock): the
   sweep's wall time, the sum of the cases' own times (cases.csv wall_time)
   over the workers, and the rest (scheduling, sending the FMUs, the client's
   writing of cases.csv).
The process runs with a BLAS pool of one thread, as Dask's workers do (distributed's
nanny sets OPENBLAS_NUM_THREADS=1 and the like) and as the `qauv` command sets it:
otherwise the metrics' numpy calls leave OpenBLAS's threads spinning into the next
case's master run, whose CPU time they add to (about 90 ms a case on this machine).
Compare the figures within one run: a loaded machine shifts them from minute to minute.
"""
import os

from qauv.cosim.engine.blas import ONE_THREAD  # standard library only: imported before numpy is

os.environ.update(ONE_THREAD)

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from machine import describe

from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.instance import Instance
from qauv.cosim.engine.instance_pool import InstancePool
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.studies.campaigns.sweep_cases import sweep_cases
from qauv.studies.campaigns.sweep_spec import apply_parameters, base_system, check_spec
from qauv.studies.metrics import COLUMNS, case_metrics
from qauv.studies.robustness.study import study_spec
from qauv.studies.scenario import scenario_reference, thrust_limits

#: Phases timed apart, before the master run that does them again (its instances are its own).
APART = ("load + instantiate", "take reset instances", "terminate + reset")


def one_case(spec, case, fmus, pool):
    """{phase: CPU seconds} of one case as a worker runs it, with `pool` (InstancePool) or fresh instances (None)."""
    times, clock = {}, [time.process_time()]

    def lap(name):
        now = time.process_time()
        times[name] = now - clock[0]
        clock[0] = now

    system = base_system(spec)
    apply_parameters(system, case.values)
    system.record = list(COLUMNS)
    lap("system")
    models, folders = fmus.prepare(system)
    lap("FMUs read and hashed")
    plan = make_plan(system, models)
    lap("plan")
    if pool is None:  # what Master.run does first: load and instantiate each FMU
        instances = [Instance(p, folders[p.fmu]) for p in plan.instances]
        for instance in instances:
            instance.free(terminate=False)
        lap("load + instantiate")
    else:
        taken = [pool.take(p, folders[p.fmu]) for p in plan.instances]
        lap("take reset instances")
        for instance in taken:
            pool.give(instance, True)
        lap("terminate + reset")
    run = Master(plan).run(None, unpacked=folders, pool=pool)
    lap("master run (instances, init, steps)")
    F_min, F_max = thrust_limits(plan)
    case_metrics(run.result, spec.t_steady, F_min, F_max, scenario_reference(plan))
    lap("metrics")
    return times


def in_process(spec, cases):
    fmus = ExtractedFMUs()
    fmus.prepare(base_system(spec))  # the first case's extraction: once per worker
    pool = InstancePool()
    try:
        for label, reuse in (("fresh instances", None), ("instances kept and reset", pool)):
            runs = [one_case(spec, case, fmus, reuse) for case in cases]
            medians = {name: statistics.median(r[name] for r in runs) for name in runs[0]}
            total = sum(seconds for name, seconds in medians.items() if name not in APART)
            print(f"one case in a worker's process, {label} (median of {len(cases)}; total {total * 1e3:.0f} ms, "
                  f"the phases marked * excluded: the master run repeats them):")
            for name, seconds in medians.items():
                share = "   *" if name in APART else f"{seconds / total:4.0%}"
                print(f"  {name:<38} {seconds * 1e3:8.1f} ms  {share}")
    finally:
        pool.close()
        fmus.close()


def on_cluster(spec, workers):
    import pandas as pd
    from distributed import LocalCluster

    from qauv.studies.campaigns.sweep import run_sweep

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        run_sweep(spec, Path(tmp), scheduler=cluster.scheduler_address, figures=False)
        wall = time.perf_counter() - started
        own = pd.read_csv(Path(tmp) / "cases.csv")["wall_time"].sum() / workers
    print(f"{spec.samples} cases on {workers} workers: {wall:.2f} s wall; the cases' own time {own:.2f} s per worker "
          f"({own / wall:.0%}); the rest {wall - own:.2f} s (scheduling, FMU files, the client's cases.csv)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cases", type=int, default=8, help="cases (default 8)")
    parser.add_argument("--stop-time", type=float, default=600.0, help="each case's mission (s; default 600)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the cluster (default 2)")
    args = parser.parse_args(argv)
    spec = study_spec("model", stop_time=args.stop_time)
    spec.samples = args.cases
    cases = sweep_cases(spec, check_spec(spec))
    print(f"machine: {describe()}")
    in_process(spec, cases)
    on_cluster(spec, args.workers)
    return 0


if __name__ == "__main__":
    sys.exit(main())
