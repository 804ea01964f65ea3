"""Benchmark: the paper's closed loop with the plant as a Model Exchange FMU integrated by the master (RK4 at
the communication step), against the same loop with the co-simulation plant (docs/model-exchange.md §5).

    python benchmarks/model_exchange.py [--repeat N] [--stop-time S]

Prints, best of N runs each, in memory (no result.csv), alternated so that a change of the machine's load
touches both: the wall time of each, their ratio, and the largest difference of their rows (every column but
the applied thrusts at the start, docs/model-exchange.md §3). The FMUs are those of --fmu-dir (default: the
FMU folder; built first when missing or stale).
"""
import argparse
import sys
import time

import numpy as np
from machine import describe

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.master import run_system
from qauv.studies.scenario import paper_system


def _system(folder, stop, model_exchange):
    system = paper_system(fmu_dir=folder, stop_time=stop)
    if model_exchange:
        plant = next(c for c in system.components if c.name == "plant")
        plant.interface, plant.solver = "model-exchange", {"name": "rk4"}
    return system


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--stop-time", type=float, default=600.0)
    parser.add_argument("--fmu-dir", default=None, help="folder of the FMUs (default: the FMU folder)")
    args = parser.parse_args()
    folder = args.fmu_dir
    build_stale(paper_system(fmu_dir=folder, stop_time=args.stop_time))
    best = {False: float("inf"), True: float("inf")}
    results = {}
    for _ in range(args.repeat):
        for model_exchange in (False, True):
            started = time.perf_counter()
            run = run_system(_system(folder, args.stop_time, model_exchange), None)
            best[model_exchange] = min(best[model_exchange], time.perf_counter() - started)
            results[model_exchange] = run.result
    cs, me = results[False], results[True]
    start = {n: int(n.endswith("_applied")) for n in cs.names}
    worst = max(np.max(np.abs(np.asarray(me[n])[start[n]:] - np.asarray(cs[n])[start[n]:])) for n in cs.names)
    print(f"machine: {describe()}")
    print(f"{args.stop_time:g} s at 0.01 s, best of {args.repeat}, in memory:")
    print(f"  co-simulation plant:   {best[False]:.3f} s")
    print(f"  Model Exchange plant:  {best[True]:.3f} s (RK4 in the master)")
    print(f"  ratio ME / CS:         {best[True] / best[False]:.2f}")
    print(f"  largest difference of the rows: {worst:.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
