"""Benchmark: what one communication step of the default mission costs, layer by layer.

    python benchmarks/step_layers.py [--repeat N] [--stop-time S]

The paper's closed loop (FMUs of fmus/, built first when missing or stale;
Gauss-Seidel [controller, plant], 0.01 s), its runs interleaved N times in
one process, and the medians printed per communication step with the
machine's name, as CPU time of this process (a loaded machine stretches wall
times many times over, CPU times far less; compare figures within one run):
1. the compiled model code alone: one PlantSimulator.step (RK4) and one
   Tracker.sample + advance, each called repeatedly at a state on the spiral;
2. the same closed loop in-process without FMI (qauv.studies.in_process), the
   model code plus a Python loop that keeps its rows;
3. the master's run in memory (no result.csv): the whole step, from the
   end of its first chunk of steps to the end of its last (loading and
   initialization left out), and what it costs beyond the model code's own (1.);
4. a run of the master that reads the clock around every FMI call: the time
   inside each FMU's fmi2DoStep and beyond its model code (the binding, the
   slave's Python step and its tuples), in fmi2GetReal/fmi2SetReal (the
   exchange), and the master's own code (the step less the FMU calls). The
   C loop reads the wall clock: each call's share of the run's wall time is
   taken as its share of the run's CPU time (a preemption falls into a call
   in proportion to its length). The clock reads make that run slower than
   3. by the figure printed.
"""
import argparse
import os
import statistics
import sys
import time
import timeit
from pathlib import Path

from machine import describe

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.master import CHUNK, Master
from qauv.cosim.engine.plan import make_plan
from qauv.fmus.packaging.compile import compile_installed
from qauv.studies.scenario import INITIAL_STATE, paper_system


def steps_time(plan, timed=False):
    """(CPU s, wall s) per step from the end of the first chunk to the end of the last, and the Run, of one run in
    memory."""
    marks = []
    run = Master(plan, timed).run(None, lambda f: marks.append((f, time.process_time(), time.perf_counter())))
    (first, cpu0, wall0), (last, cpu1, wall1) = marks[0], marks[-1]
    steps = (last - first) * plan.n_steps
    return (cpu1 - cpu0) / steps, (wall1 - wall0) / steps, run


def model_calls(calls):
    """CPU seconds of one plant step and of one controller sample + advance, 30 s into the mission."""
    from qauv.controller import Tracker
    from qauv.plant import STATE_NAMES, PlantSimulator, Vehicle

    vehicle = Vehicle()
    plant = PlantSimulator(vehicle, [INITIAL_STATE.get(f"{n}_init", 0.0) for n in STATE_NAMES])
    tracker = Tracker(vehicle=vehicle)
    t = 0.0
    for _ in range(3000):  # on the spiral
        sample = tracker.sample(t, plant.state)
        tracker.advance(sample, 0.01)
        plant.step(sample.outputs[:4], 0.01, t)
        t += 0.01
    state, command = plant.state, sample.outputs[:4]

    def plant_step():
        plant.state = state
        plant.step(command, 0.01, t)

    def controller_step():
        tracker.advance(tracker.sample(t, state), 0.01)

    return tuple(timeit.Timer(f, timer=time.process_time).timeit(calls) / calls for f in (plant_step, controller_step))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeat", type=int, default=7, help="interleaved repeats; medians count (default 7)")
    parser.add_argument("--stop-time", type=float, default=600.0, help="mission length in s (default 600)")
    args = parser.parse_args(argv)
    system = paper_system(stop_time=args.stop_time)
    if round(system.stop_time / system.step) < 2 * CHUNK:
        parser.error(f"--stop-time: {args.stop_time:g} s is too short: the steps are timed from the end of the first "
                     f"chunk of {CHUNK} steps to the end of the last, at least {2 * CHUNK * system.step:g} s expected")
    build_stale(system)
    compile_installed()
    from qauv.fmus.slaves.compiled import compilation_note
    from qauv.studies.in_process import closed_loop

    if compilation_note("qauv") is not None:
        sys.exit(f"the in-process model code is not compiled: {compilation_note('qauv')}")
    plan = make_plan(system)
    steps = plan.n_steps
    print(f"machine: {describe()}")
    runs = []
    for _ in range(args.repeat):
        plant, controller = model_calls(20000)
        started = time.process_time()
        closed_loop(INITIAL_STATE, steps, plan.step)
        loop = time.process_time() - started
        memory, _, _ = steps_time(plan)
        timed, wall, run = steps_time(plan, timed=True)
        share = timed / wall / steps  # CPU per step of the timed run per wall s of its calls over all its steps
        do_step = {i: s for (i, kind), s in run.timings.items() if kind == "step"}
        runs.append({"plant": plant, "controller": controller, "loop": loop / steps, "memory": memory, "timed": timed,
                     "exchange": sum(s for (_, k), s in run.timings.items() if k != "step") * share,
                     **{f"step {i}": s * share for i, s in do_step.items()}})
    m = {name: statistics.median(r[name] for r in runs) for name in runs[0]}
    us = {name: f"{value * 1e6:6.2f} us" for name, value in m.items()}
    model = m["plant"] + m["controller"]
    fmi_steps = sum(v for k, v in m.items() if k.startswith("step "))
    print(f"{args.stop_time:g} s at {plan.step:g} s ({steps} steps), CPU time per step, median of {args.repeat} "
          f"interleaved repeats:")
    print(f"1. compiled model code: plant step {us['plant']}, controller sample + advance {us['controller']}, "
          f"together {model * 1e6:6.2f} us")
    print(f"2. the loop in-process, no FMI: {us['loop']} ({(m['loop'] - model) * 1e6:+.2f} us beyond 1.)")
    print(f"3. the master, in memory: {us['memory']}; beyond the model code's own: "
          f"{(m['memory'] - model) * 1e6:6.2f} us (target <= 1 us); the mission's steps {m['memory'] * steps:.3f} s")
    print(f"4. the master with every FMI call timed: {us['timed']} ({(m['timed'] - m['memory']) * 1e6:+.2f} us "
          f"the clock reads)")
    own = {"QAUVPlant": m["plant"], "QAUVController": m["controller"]}
    for name in sorted(k for k in m if k.startswith("step ")):
        instance = name.removeprefix("step ")
        fmu = next(p.fmu for p in plan.instances if p.name == instance)
        beyond = m[name] - own.get(Path(fmu).stem, 0.0)
        print(f"   fmi2DoStep {instance}: {us[name]}, beyond its model code {beyond * 1e6:6.2f} us")
    print(f"   fmi2GetReal/fmi2SetReal (the exchange): {us['exchange']}")
    print(f"   the master's own code (the step less the FMU calls): "
          f"{(m['timed'] - fmi_steps - m['exchange']) * 1e6:6.2f} us")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
