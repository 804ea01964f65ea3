"""Benchmark: cases per minute of `qauv sweep` with 1 and 2 Dask workers, and a whole robustness study.

    python benchmarks/sweep.py [--cases N] [--stop-time S] [--repeat R] [--study NAME] [--study-stop-time S]

Prints:
1. cases per minute of a sweep of N cases (the paper's closed loop, random
   plant parameters) of S-s runs on a LocalCluster of 1 and of 2 worker
   processes (started before the clock; each case in its worker's process,
   in memory with the metrics' columns only), counted until the last case is
   done, with the whole sweep's wall time (its figures drawn after) beside it,
   and the scaling efficiency rate(2) / (2 rate(1));
2. the wall time of `qauv robustness --study NAME --stop-time S` (cluster
   start-up included), with the FMUs in fmus/ (built first when missing or stale).
"""
import argparse
import tempfile
import time
from pathlib import Path

from distributed import LocalCluster

from qauv.studies.campaigns.sweep import run_sweep
from qauv.studies.campaigns.sweep_spec import loads_spec
from qauv.studies.commands.sweep import prepare
from qauv.studies.robustness.campaign import run_robustness
from qauv.studies.robustness.study import checked_studies, study_spec


def rate(spec, workers, out):
    """(cases per minute, whole sweep in s) of `spec` on a fresh LocalCluster of `workers` processes.

    The cluster's start-up is not timed. The rate counts from the call of run_sweep (spec check, FMU
    files sent to the workers) to the last case done; the whole sweep adds the figures drawn after it.
    """
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:
        done = []  # when the last case was done (progress is also called while nothing changes)
        started = time.perf_counter()
        run_sweep(spec, out, scheduler=cluster.scheduler_address,
                  progress=lambda fraction, detail: fraction < 1 or done or done.append(time.perf_counter()))
        return 60 * spec.samples / (done[0] - started), time.perf_counter() - started


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=16)
    p.add_argument("--stop-time", type=float, default=60.0)
    p.add_argument("--study", default="model")
    p.add_argument("--study-stop-time", type=float, default=60.0)
    p.add_argument("--repeat", type=int, default=1,
                   help="sweeps of each worker count, 1 and 2 workers in turn; the fastest of each counts")
    args = p.parse_args()
    spec = loads_spec(f"stop_time = {args.stop_time}\nt_steady = {args.stop_time / 2}\n[random]\n"
                      f"samples = {args.cases}\nseed = 1\n[random.parameters]\nplant.m = {{ relative = 0.2 }}\n",
                      "benchmark")
    prepare([spec, study_spec(args.study)], argparse.Namespace(workers=None, wait_workers=60.0, command="benchmark"))
    with tempfile.TemporaryDirectory() as tmp:
        runs = {1: (0.0, 0.0), 2: (0.0, 0.0)}
        for k in range(args.repeat):
            for n in (1, 2):
                runs[n] = max(runs[n], rate(spec, n, Path(tmp) / f"w{n}-{k}"))
        rates = {n: r for n, (r, _) in runs.items()}
        for n, (r, wall) in runs.items():
            print(f"{args.cases} cases of {args.stop_time:g} s, {n} worker{'s' * (n > 1)}: {r:.1f} cases/min "
                  f"(whole sweep with its figures {wall:.1f} s)")
        print(f"2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (scaling efficiency {rates[2] / (2 * rates[1]):.0%})")
        specs = checked_studies([args.study], args.study_stop_time)
        started = time.perf_counter()
        run_robustness(specs, Path(tmp) / "robustness")
        wall = time.perf_counter() - started
        cases = len((Path(tmp) / "robustness" / args.study / "cases.csv").read_text().splitlines()) - 1
        print(f"qauv robustness --study {args.study} --stop-time {args.study_stop_time:g} ({cases} cases, "
              f"2 workers): {wall:.1f} s wall")


if __name__ == "__main__":
    main()
