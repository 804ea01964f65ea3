"""Benchmark: the cost of the sensing loop against the ideal loop, both under the master, in one process.

    python benchmarks/sensing.py [--stop-time S] [--repeat N]

Prints, best of N, the CPU time of the master's process (on a loaded machine the wall time says
more of the load than of the loop) for the paper's closed loop (plant, controller) and for the
same loop with sensors and the navigation filter between them (`qauv run --sensing`), in
memory (no result.csv), with the FMUs of the FMU folder (built first when missing), and the
ratio of the two (docs/performance.md).
"""
import argparse
import time

from machine import describe

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.studies.scenario import paper_system


def cpu_seconds(system):
    """(CPU s, wall s) of one in-memory run of `system` under the master."""
    plan = make_plan(system)
    cpu, wall = time.process_time(), time.perf_counter()
    Master(plan).run(None)
    return time.process_time() - cpu, time.perf_counter() - wall


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=600.0)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    systems = {"ideal": paper_system(stop_time=args.stop_time), "sensing": paper_system(stop_time=args.stop_time,
                                                                                        sensing={})}
    for system in systems.values():
        build_stale(system)
    print(f"machine: {describe()}")
    print(f"{args.stop_time:g} s at 0.01 s, best of {args.repeat}")
    best = {}
    for name, system in systems.items():
        runs = [cpu_seconds(system) for _ in range(args.repeat)]
        best[name] = min(runs)
        print(f"{name}: {best[name][0]:.2f} s CPU ({best[name][1]:.2f} s wall)")
    print(f"sensing / ideal: {best['sensing'][0] / best['ideal'][0]:.2f} (CPU)")


if __name__ == "__main__":
    main()
