"""Benchmark: the default 600-s mission at 0.01 s (60,000 exchanges) under the master, layer by layer.

    python benchmarks/closed_loop.py [--repeat N] [--stop-time S]

Prints, best of N, on the machine it names:
1. wall time and real-time factor (simulated s per wall s) of the paper's
   closed loop with the FMUs in fmus/ (built first when missing or stale),
   result.csv included, with the CPU time of the process that formats
   result.csv (beside the master, on another core), and of the same run in
   memory (no file);
2. where that time goes, in a run that times every fmi2DoStep and
   fmi2GetReal/fmi2SetReal call (the master's C loop reads the clock around
   each, which makes it a little slower): the time inside the FMUs' functions,
   the master's own code (this process's CPU time less that), and the rest of
   the wall time, spent waiting for the writer process; then the same closed
   loop of the FMI 3.0 FMUs in fmus/fmi3/ (built first when missing or stale),
   in memory beside the FMI 2.0 one, and whether their rows are equal bit for
   bit (docs/fmi3.md);
3. the model code alone: the same loop in-process without FMI (PlantSimulator +
   Tracker), compiled (fmus/packaging/compile.py) and from the Python source, with the
   CPU cost of one plant step (RK4) and one controller sample + advance (as
   benchmarks/step_layers.py measures them), each route in its own process;
4. each FMU through fmpy's convenience call `fmpy.simulate_fmu` over the same
   600 s (the plant driven by the commands the in-process loop computed, the
   controller fed its states): fmpy's own layer;
5. the whole `qauv run` (600 s, result.csv, figures) as a command, minus
   `qauv run --stop-time 0.01` (start-up: imports, build check, figures).
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import describe

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.fmus.packaging.build import build_fmu, is_stale
from qauv.fmus.packaging.compile import PURE_PYTHON_VARIABLE, compile_installed
from qauv.studies.scenario import INITIAL_STATE, paper_system

#: Run in a process of its own: the in-process loop and the per-step costs of the model code, as JSON.
MODEL_CODE = """
import json, sys, time
sys.path.insert(0, sys.argv[3])  # benchmarks/
from step_layers import model_calls
from qauv.studies.in_process import closed_loop
from qauv.studies.scenario import INITIAL_STATE
from qauv.fmus.slaves.compiled import compilation_note

steps, repeat = int(sys.argv[1]), int(sys.argv[2])
loop = []
for _ in range(repeat):
    start = time.perf_counter()
    closed_loop(INITIAL_STATE, steps, 0.01)
    loop.append(time.perf_counter() - start)
per_call = dict(zip(("plant", "controller"), model_calls(20000)))
print(json.dumps({"loop": min(loop), "compiled": compilation_note("qauv") is None, **per_call}))
"""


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
    compile_installed()
    steps = round(system.stop_time / system.step)
    print(f"machine: {describe()}")
    with tempfile.TemporaryDirectory(prefix="qauv_benchmark_") as tmp:
        report_master(system, steps, args.repeat, Path(tmp) / "result.csv")
        report_fmi3(system, args.repeat)
        report_model_code(steps, args.repeat)
        report_fmpy(system, steps, args.repeat)
        report_command(system, args.repeat, Path(tmp))
    return 0


def report_master(system, steps, repeat, result):
    """1. and 2. of the module docstring."""
    plan = make_plan(system)

    def plain():
        cpu = child_cpu()
        run = Master(plan).run(result)
        return run.wall_time, child_cpu() - cpu

    def in_memory():
        return (Master(plan).run(None).wall_time,)

    def instrumented():  # (wall time, time in the FMU calls, this process's CPU time), all of one run
        cpu = time.process_time()
        run = Master(plan, timed=True).run(result)
        return run.wall_time, run.timings, time.process_time() - cpu

    wall, writer_cpu = best(repeat, plain)
    memory_wall, = best(repeat, in_memory)
    timed_wall, totals, timed_cpu = best(repeat, instrumented)
    do_step = {i: t for (i, kind), t in totals.items() if kind == "step"}
    exchange = sum(t for (_, kind), t in totals.items() if kind != "step")

    def line(label, seconds, per_step=True):
        rate = f"  {seconds / steps * 1e6:5.2f} us/step" if per_step else ""
        print(f"  {label:<26} {seconds:6.3f} s  {seconds / timed_wall:4.0%}{rate}")

    print(f"mission: {system.stop_time:g} s at {system.step:g} s ({steps} exchanges), Gauss-Seidel [controller, plant]")
    print(f"master run, result.csv written: {wall:.3f} s wall, real-time factor {system.stop_time / wall:.0f}; "
          f"its writer process formats result.csv in {writer_cpu:.3f} s CPU beside the master")
    print(f"the same run in memory (no result.csv): {memory_wall:.3f} s wall, "
          f"real-time factor {system.stop_time / memory_wall:.0f}")
    print(f"where the time goes, a run with every FMI call timed ({timed_wall:.3f} s wall):")
    for instance, t in sorted(do_step.items()):
        line(f"fmi2DoStep {instance}", t)
    line("fmi2GetReal/SetReal", exchange)
    line("master's own code (CPU)", timed_cpu - sum(do_step.values()) - exchange)
    line("waiting for result.csv", timed_wall - timed_cpu, per_step=False)


def report_fmi3(system, repeat, folder=Path("fmus/fmi3")):
    """1. of the module docstring, its FMI 3.0 part: both runs in memory, the faster of `repeat` each."""
    fmi3 = paper_system(fmu_dir=folder, stop_time=system.stop_time)
    for component in fmi3.components:
        if is_stale(component.fmu.stem, folder):
            build_fmu(component.fmu.stem, folder, fmi_version=3)
    runs = {}
    for label, plan in (("FMI 2.0", make_plan(system)), ("FMI 3.0", make_plan(fmi3))):
        runs[label] = min((Master(plan).run(None) for _ in range(repeat)), key=lambda run: run.wall_time)
    same = np.array_equal(runs["FMI 2.0"].result.data, runs["FMI 3.0"].result.data)
    print("the closed loop in memory, FMI 2.0 and FMI 3.0 FMUs: " + ", ".join(
        f"{label} {run.wall_time:.3f} s wall (real-time factor {system.stop_time / run.wall_time:.0f})"
        for label, run in runs.items()) + f"; rows equal bit for bit: {'yes' if same else 'NO'}")


def report_model_code(steps, repeat):
    """3. of the module docstring: each route in a process of its own."""
    print("model code in-process (PlantSimulator + Tracker, no FMI):")
    for label, pure in (("compiled", False), ("Python source", True)):
        env = {k: v for k, v in os.environ.items() if k != PURE_PYTHON_VARIABLE}
        if pure:
            env[PURE_PYTHON_VARIABLE] = "1"
        argv = [sys.executable, "-c", MODEL_CODE, str(steps), str(repeat), str(Path(__file__).parent)]
        out = subprocess.run(argv, env=env, capture_output=True, text=True, check=True).stdout
        r = json.loads(out.splitlines()[-1])
        route = label if r["compiled"] == (not pure) else f"{label} (NOT AS ASKED: compiled = {r['compiled']})"
        print(f"  {route:<14} loop {r['loop']:5.2f} s (real-time factor {steps * 0.01 / r['loop']:.0f}); "
              f"plant step {r['plant'] * 1e6:5.2f} us, controller sample + advance {r['controller'] * 1e6:5.2f} us")


def report_fmpy(system, steps, repeat):
    """4. of the module docstring."""
    import fmpy

    from qauv.plant import STATE_NAMES
    from qauv.studies.in_process import closed_loop

    states, commands = closed_loop(INITIAL_STATE, steps, system.step)
    drives = {"QAUVPlant": (commands, [f"F{i}" for i in range(1, 5)], INITIAL_STATE),
              "QAUVController": (states, list(STATE_NAMES), {})}
    print(f"fmpy.simulate_fmu, each FMU alone over {system.stop_time:g} s at {system.step:g} s, inputs from a table "
          "(inputs not listed, e.g. the current, zero):")
    for component in system.components:
        name = Path(component.fmu).stem
        values, names, start = drives[name]
        inputs = [v.name for v in fmpy.read_model_description(str(component.fmu)).modelVariables
                  if v.causality == "input"]
        signals = np.zeros(steps + 1, dtype=[("time", float)] + [(n, float) for n in inputs])
        signals["time"] = system.step * np.arange(steps + 1)
        for i, n in enumerate(names):
            signals[n] = values[:, i]

        def simulate(fmu=str(component.fmu), start=start, signals=signals):
            start_time = time.perf_counter()
            fmpy.simulate_fmu(fmu, stop_time=system.stop_time, step_size=system.step,
                              output_interval=system.step, start_values=start, input=signals, validate=False)
            return time.perf_counter() - start_time, None

        wall, _ = best(repeat, simulate)
        print(f"  {name:<15} {wall:6.2f} s wall")


def report_command(system, repeat, tmp):
    """5. of the module docstring."""

    def command(*arguments):
        def run():
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "qauv.cli", "run", *arguments, "--out", str(tmp / "run")],
                           check=True, capture_output=True)
            return time.perf_counter() - start, None
        return best(repeat, run)[0]

    short = command("--stop-time", "0.01")
    whole = command("--stop-time", f"{system.stop_time:g}")
    print(f"qauv run (result.csv and figures): {whole:.2f} s for {system.stop_time:g} s; "
          f"--stop-time 0.01: {short:.2f} s (start-up); the difference {whole - short:.2f} s")


if __name__ == "__main__":
    sys.exit(main())
