"""Benchmark: the default 600-s mission at 0.01 s (60,000 exchanges) under the master, and its floor.

    python benchmarks/closed_loop.py [--repeat N] [--stop-time S]

Prints, best of N:
1. wall time and real-time factor (simulated s per wall s) of the paper's
   closed loop with the FMUs in fmus/ (built first when missing or stale),
   result.csv included;
2. where that time goes: a second, instrumented run times every fmi2DoStep
   and fmi2GetReal/fmi2SetReal call; the master's own share is the plain run's
   wall time minus the time inside the FMUs' functions; the CPU time of the
   process that formats result.csv (it runs beside the master, on another core);
3. the same loop in-process without FMI (PlantSimulator + Tracker), the floor.
"""
import argparse
import resource
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from qauv.cosim.studies.in_process import closed_loop
from qauv.cosim.engine.master import run_system
from qauv.cosim.studies.prebuild import build_stale
from qauv.cosim.studies.scenario import INITIAL_STATE, paper_system


def timed(totals):
    """A master `wrap` that adds each call's duration (s) to totals[(instance, kind)]."""
    clock = time.perf_counter

    def wrap(instance, kind, function):
        key = (instance, kind)

        def call(*args):
            start = clock()
            status = function(*args)
            totals[key] += clock() - start
            return status
        return call
    return wrap


def child_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def best(repeat, function):
    return min((function() for _ in range(repeat)), key=lambda r: r[0])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=1, help="runs of each kind; the fastest counts (default 1)")
    parser.add_argument("--stop-time", type=float, default=600.0, help="mission length in s (default 600)")
    args = parser.parse_args(argv)
    system = paper_system(stop_time=args.stop_time)
    build_stale(system)
    steps = round(system.stop_time / system.step)
    with tempfile.TemporaryDirectory(prefix="qauv_benchmark_") as tmp:
        report(system, steps, args.repeat, Path(tmp) / "result.csv")
    return 0


def report(system, steps, repeat, result):
    """Run and print the three measurements (see the module docstring)."""

    def plain():
        cpu = child_cpu()
        run = run_system(system, result)
        return run.wall_time, child_cpu() - cpu

    def instrumented():
        totals = Counter()
        run = run_system(system, result, wrap=timed(totals))
        return run.wall_time, totals

    def floor():
        start = time.perf_counter()
        closed_loop(INITIAL_STATE, steps, system.step)
        return time.perf_counter() - start, None

    wall, writer_cpu = best(repeat, plain)
    _, totals = best(repeat, instrumented)
    in_process, _ = best(repeat, floor)
    do_step = {i: t for (i, kind), t in totals.items() if kind == "step"}
    exchange = sum(t for (_, kind), t in totals.items() if kind != "step")
    master = wall - sum(do_step.values()) - exchange
    print(f"mission: {system.stop_time:g} s at {system.step:g} s ({steps} exchanges), Gauss-Seidel [controller, plant]")
    print(f"master run: {wall:.2f} s wall, real-time factor {system.stop_time / wall:.0f}")
    for instance, t in sorted(do_step.items()):
        print(f"  fmi2DoStep {instance:<10} {t:6.2f} s  {t / wall:4.0%}  {t / steps * 1e6:5.1f} us/step")
    print(f"  fmi2GetReal/SetReal   {exchange:6.2f} s  {exchange / wall:4.0%}  {exchange / steps * 1e6:5.1f} us/step"
          "  (inside the FMUs)")
    print(f"  master's own code     {master:6.2f} s  {master / wall:4.0%}  {master / steps * 1e6:5.1f} us/step")
    print(f"  outside fmi2DoStep    {wall - sum(do_step.values()):6.2f} s  "
          f"{(wall - sum(do_step.values())) / wall:4.0%}")
    print(f"  result.csv formatting {writer_cpu:6.2f} s CPU in the writer process, beside the master")
    print(f"in-process floor (PlantSimulator + Tracker, no FMI): {in_process:.2f} s, "
          f"real-time factor {system.stop_time / in_process:.0f}")


if __name__ == "__main__":
    sys.exit(main())
