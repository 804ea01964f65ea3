"""Start-up of `qauv run`: the whole command against the imports it cannot avoid, where its time goes, and the
least wall time its CPU time allows on this machine's cores.

Runs, in turn, 7 pairs (--pairs) of `qauv run --out DIR` (the paper's 600-s
mission with its five figures) and `python -c "import numpy, fmpy,
matplotlib.pyplot"`, from a temporary folder, and prints the median wall time
and CPU time (user + system, of the command and every process it waited for:
result.csv's writer, the figure worker and its fork) of each, the median of
the pairs' ratios, and the floor: the CPU time of `qauv run` spread over every
core, the least wall time any schedule of that work can take. Then the split
of the same work one step after the other in one process: imports,
extraction (from the cache, and into a fresh folder for comparison),
simulation, figures. The FMUs are found or built first (not timed). The
commands run with bytecode caching on, as an installed package runs (an
environment's PYTHONDONTWRITEBYTECODE would have every start compile qauv's
modules anew). `--qauv PATH` times another installation's `qauv` (e.g. an
older one, or a `pip install .` rather than an editable one) by the same
pairs; the split is this installation's. Ratios on a loaded machine are
noisy: run it on an idle one for figures to quote.

    python benchmarks/startup.py [--pairs 7] [--qauv PATH]
"""
import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The imports `qauv run` cannot avoid: the array library, the FMI library and the plotting library.
BASELINE = [sys.executable, "-c", "import numpy, fmpy, matplotlib.pyplot"]

#: One run of `qauv run`'s steps in one process, each timed, printed as `split NAME: WALL CPU` lines (s; CPU: of
#: this process and the processes it waited for).
SPLIT = """
import resource, sys, tempfile, time
from pathlib import Path
def now():
    used = [resource.getrusage(who) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN)]
    return time.perf_counter(), sum(r.ru_utime + r.ru_stime for r in used)
t0 = now()
import numpy, fmpy, matplotlib.pyplot
from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.master import Master
from qauv.cosim.commands.running import planned
from qauv.studies.figures import plots
from qauv.studies.run.default_system import PAPER
from qauv.studies.run.report import report
from qauv.fmus.packaging.cache import cache_root
t1 = now()
plan = planned(None, PAPER)
t2 = now()
unpacked = ExtractedFMUs(cache_root() / "extracted").unpacked(plan)
t3 = now()
with tempfile.TemporaryDirectory() as fresh:
    ExtractedFMUs(fresh).unpacked(plan)
    t4 = now()
out = Path(sys.argv[1])
outcome = Master(plan).run(out / "result.csv", keep=True, unpacked=unpacked)
t5 = now()
report(plan, outcome, out)  # no worker: drawn here (and in a fork)
t6 = now()
for name, (a, b) in (("imports (numpy, fmpy, matplotlib, qauv)", (t0, t1)), ("planning (model descriptions)", (t1, t2)),
                     ("extraction (cached)", (t2, t3)), ("extraction (fresh, not in qauv run)", (t3, t4)),
                     ("simulation (and result.csv's writer)", (t4, t5)), ("figures (two processes)", (t5, t6))):
    print(f"split {name}: {b[0] - a[0]:.3f} {b[1] - a[1]:.3f}")
"""


#: The environment of the timed commands: bytecode cached, as for an installed package.
ENV = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}


def timed(command, cwd):
    """(wall, CPU) time (s) of one run of `command` in `cwd`; CPU: user + system of it and every process it waited
    for. Its output is discarded, a failure stops the benchmark."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=7, help="pairs run in turn (default 7)")
    parser.add_argument("--qauv", default=shutil.which("qauv", path=Path(sys.executable).parent),
                        help="the qauv command to time (default: this Python's)")
    args = parser.parse_args(argv)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    with tempfile.TemporaryDirectory(prefix="qauv_startup_") as tmp:
        tmp = Path(tmp)
        run = [args.qauv, "run", "--out", str(tmp / "run")]
        timed(run, tmp)  # finds or builds the FMUs (and fills the extraction cache) untimed
        pairs = [(timed(run, tmp), timed(BASELINE, tmp)) for _ in range(args.pairs)]
        timed([sys.executable, "-m", "qauv.cli", "run", "--stop-time", "0.01", "--out", str(tmp / "warm")],
              tmp)  # this installation's FMUs, for the split
        split = subprocess.run([sys.executable, "-c", SPLIT, str(tmp / "split")], cwd=tmp, check=True,
                               capture_output=True, text=True, env=ENV).stdout
    (run_wall, run_cpu), (import_wall, import_cpu) = [[statistics.median(t[k] for t in times) for k in (0, 1)]
                                                      for times in zip(*pairs)]
    floor = run_cpu / cores
    ratio = statistics.median(r[0] / i[0] for r, i in pairs)
    print(f"{args.pairs} pairs in turn, median wall and CPU time:")
    print(f"  qauv run (600 s, five figures)                     {run_wall:.2f} s  CPU {run_cpu:.2f} s")
    print(f"  python -c 'import numpy, fmpy, matplotlib.pyplot'  {import_wall:.2f} s  CPU {import_cpu:.2f} s")
    print(f"  ratio (median of the pairs' wall-time ratios)      {ratio:.2f}")
    print(f"  floor: qauv run's CPU time over {cores} cores          {floor:.2f} s, "
          f"{floor / import_wall:.2f} x the imports")
    print("split of the same work one step after the other in one process (wall s, CPU s):")
    for line in split.splitlines():
        if line.startswith("split "):  # the figures' "wrote ..." lines are not
            name, seconds = line.removeprefix("split ").rsplit(": ", 1)
            wall, cpu = map(float, seconds.split())
            print(f"  {name:42} {wall:5.2f}  {cpu:5.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
