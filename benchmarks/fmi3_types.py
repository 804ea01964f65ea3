"""Benchmark: the master's C stepping loop moving FMI 3.0 values of each type (docs/fmi3.md §3).

    python benchmarks/fmi3_types.py [--repeat N] [--steps N]

Two instances of the FMI 3.0 C test FMU tests/c_fmu_sources/signals3.c (compiled here
with `cc`), a feeding b (Jacobi), in memory, through three connections of one
set of types at a time: Float64, Int32 and Boolean (the types of our FMUs);
Int64, UInt64 and Int8; Float32, an Enumeration and Int32. Each step is the
same number of FMI calls (3 sets, 2 fmi3DoStep, 6 gets: each output kind of
each instance is read by one call), so equal times say that the new types cost
what the others do. Prints, best of N (the sets run in turn, N rounds, so
that a change of the machine's load falls on all of them), the wall time per
communication step.
"""
import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from c_fmus import build_c_fmu  # noqa: E402

from qauv.cosim.engine.master import Master  # noqa: E402
from qauv.cosim.engine.plan import make_plan  # noqa: E402
from qauv.cosim.engine.system import Component, Connection, System  # noqa: E402

SETS = {
    "Float64, Int32, Boolean": ("r", "i", "b"),
    "Int64, UInt64, Int8": ("i64", "u64", "i8"),
    "Float32, Enumeration, Int32": ("f32", "e", "i"),
}


def system(fmu, prefixes, steps):
    """a -> b through the outputs `prefixes`_out, recording b's; `steps` steps of 1 ms."""
    links = [Connection("a", f"{p}_out", "b", f"{p}_in") for p in prefixes]
    return System([Component("a", fmu, {}), Component("b", fmu, {})], links, coupling="jacobi",
                  stop_time=steps * 1e-3, step=1e-3, record=[f"b.{p}_out" for p in prefixes])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3, help="runs of each kind; the fastest counts (default 3)")
    parser.add_argument("--steps", type=int, default=200_000, help="communication steps per run (default 200000)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="qauv_benchmark_") as tmp:
        fmu = build_c_fmu("signals3", tmp)
        plans = {label: make_plan(system(fmu, prefixes, args.steps)) for label, prefixes in SETS.items()}
        best = {label: float("inf") for label in plans}
        for _ in range(args.repeat):
            for label, plan in plans.items():
                best[label] = min(best[label], Master(plan).run(None).wall_time)
        print(f"signals3 a -> b, Jacobi, {args.steps} steps, in memory, best of {args.repeat}:")
        for label, wall in best.items():
            print(f"  {label:<28} {wall / args.steps * 1e6:6.3f} us/step wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
