"""Benchmark: the mission under the master against the same closed loop written as a plain numpy loop.

    python benchmarks/numpy_loop.py [--repeat N] [--stop-time S]

The plain loop is the paper's closed loop as a user would write it around the
package's equations, without FMI: the controller (qauv.controller.Tracker,
sample and advance) and a fourth-order Runge-Kutta step of the plant's numpy
right-hand side (qauv.plant.analysis.derivative), both from their Python
sources (QAUV_PURE_PYTHON=1, in a process of its own). Against it, in this
process: the master's run of the same mission in memory (its steps, as
benchmarks/step_layers.py times them) and the compiled model code alone (one
PlantSimulator.step and one Tracker sample + advance per step). Prints, with
the machine's name, the medians of N interleaved repeats in CPU time: the
plain loop, the master and their ratio (target <= 0.02), and the compiled
model code's own ratio to the plain loop, which no master that calls that
code can go below; and how far the plain loop's final position is from the
master's (the same loop: a rounding apart).
"""
import argparse
import os
import statistics
import subprocess
import sys

from machine import describe
from step_layers import model_calls, steps_time

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.plan import make_plan
from qauv.fmus.packaging.compile import PURE_PYTHON_VARIABLE
from qauv.studies.scenario import paper_system

#: The plain loop, run in a process of its own with the model code from its sources: its CPU s, then the final
#: x, y, z (m).
PLAIN = """
import sys, time
import numpy as np
from qauv.controller import Tracker
from qauv.plant import STATE_NAMES
from qauv.plant.analysis import derivative
from qauv.studies.scenario import INITIAL_STATE

steps, h = int(sys.argv[1]), float(sys.argv[2])
x = np.array([float(INITIAL_STATE.get(f"{n}_init", 0.0)) for n in STATE_NAMES])
tracker = Tracker()
started = time.process_time()
for k in range(steps):
    sample = tracker.sample(k * h, tuple(x.tolist()))
    tracker.advance(sample, h)
    F = np.array(sample.outputs[:4])
    k1 = derivative(x, F)
    k2 = derivative(x + h / 2 * k1, F)
    k3 = derivative(x + h / 2 * k2, F)
    k4 = derivative(x + h * k3, F)
    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
print(time.process_time() - started, *x[:3].tolist())
"""


def plain_loop(steps, h):
    """(CPU s, final (x, y, z) in m) of the plain loop over `steps` steps of h s, from the sources."""
    env = {**os.environ, PURE_PYTHON_VARIABLE: "1"}
    out = subprocess.run([sys.executable, "-c", PLAIN, str(steps), repr(h)], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    return float(out[0]), [float(v) for v in out[1:4]]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=3, help="interleaved repeats; medians count (default 3)")
    parser.add_argument("--stop-time", type=float, default=600.0, help="mission length in s (default 600)")
    args = parser.parse_args(argv)
    system = paper_system(stop_time=args.stop_time)
    build_stale(system)
    plan = make_plan(system)
    steps = plan.n_steps
    print(f"machine: {describe()}")
    runs = []
    for _ in range(args.repeat):
        plain, position = plain_loop(steps, plan.step)
        per_step, _, run = steps_time(plan)
        plant, controller = model_calls(20000)
        master_position = [run.result[f"plant.{axis}"][-1] for axis in "xyz"]
        runs.append({"plain": plain, "master": per_step * steps, "model": (plant + controller) * steps,
                     "apart": max(abs(a - b) for a, b in zip(position, master_position))})
    m = {name: statistics.median(r[name] for r in runs) for name in runs[0]}
    print(f"{args.stop_time:g} s at {plan.step:g} s ({steps} steps), CPU time, median of {args.repeat} interleaved "
          f"repeats:")
    print(f"the plain numpy loop (model code from its sources): {m['plain']:.2f} s "
          f"({m['plain'] / steps * 1e6:.1f} us a step); its final position {m['apart']:.1e} m from the master's")
    print(f"the master, in memory: {m['master']:.3f} s; / the plain loop: {m['master'] / m['plain']:.4f} "
          f"(target <= 0.02: {'yes' if m['master'] / m['plain'] <= 0.02 else 'NO'})")
    print(f"the compiled model code alone: {m['model']:.3f} s; / the plain loop: {m['model'] / m['plain']:.4f}, the "
          f"least ratio of a master that calls it")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
