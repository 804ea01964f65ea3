"""Start-up of `qauv run`: the whole command against the imports it cannot avoid, and where its time goes.

Runs, in turn, 7 pairs (--pairs) of `qauv run --out DIR` (the paper's 600-s
mission with its five figures) and `python -c "import numpy, fmpy,
matplotlib.pyplot"`, from a temporary folder, and prints the median wall time
of each, the median of the pairs' ratios, then the split of one run of the
same steps in one process: imports, extraction (from the cache, and into a
fresh folder for comparison), simulation, figures. The FMUs are found or built
first (not timed). `--qauv PATH` times another installation's `qauv` (e.g. an
older one) by the same pairs; the split is this installation's. Ratios on a
loaded machine are noisy: run it on an idle one for figures to quote.

    python benchmarks/startup.py [--pairs 7] [--qauv PATH]
"""
import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The imports `qauv run` cannot avoid: the array library, the FMI library and the plotting library.
BASELINE = [sys.executable, "-c", "import numpy, fmpy, matplotlib.pyplot"]

#: One run of `qauv run`'s steps in one process, each timed (perf_counter), printed as `split NAME: SECONDS` lines.
SPLIT = """
import sys, tempfile, time
from pathlib import Path
t0 = time.perf_counter()
import numpy, fmpy, matplotlib.pyplot
from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.master import Master
from qauv.cosim.commands.planning import planned
from qauv.studies import plots
from qauv.studies.default_system import PAPER
from qauv.studies.run_report import report
from qauv.fmus.packaging.cache import cache_root
t1 = time.perf_counter()
plan = planned(None, PAPER)
t2 = time.perf_counter()
unpacked = ExtractedFMUs(cache_root() / "extracted").unpacked(plan)
t3 = time.perf_counter()
with tempfile.TemporaryDirectory() as fresh:
    ExtractedFMUs(fresh).unpacked(plan)
    t4 = time.perf_counter()
out = Path(sys.argv[1])
outcome = Master(plan).run(out / "result.csv", keep=True, unpacked=unpacked)
t5 = time.perf_counter()
report(plan, outcome, out)
t6 = time.perf_counter()
for name, seconds in (("imports", t1 - t0), ("planning (model descriptions)", t2 - t1),
                      ("extraction (cached)", t3 - t2), ("extraction (fresh, not in qauv run)", t4 - t3),
                      ("simulation", t5 - t4), ("figures", t6 - t5)):
    print(f"split {name}: {seconds:.3f}")
"""


def wall(command, cwd):
    """Wall time (s) of one run of `command` in `cwd`; its output is discarded, a failure stops the benchmark."""
    started = time.perf_counter()
    subprocess.run(command, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=7, help="pairs run in turn (default 7)")
    parser.add_argument("--qauv", default=shutil.which("qauv", path=Path(sys.executable).parent),
                        help="the qauv command to time (default: this Python's)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="qauv_startup_") as tmp:
        tmp = Path(tmp)
        run = [args.qauv, "run", "--out", str(tmp / "run")]
        wall(run, tmp)  # finds or builds the FMUs (and fills the extraction cache) untimed
        pairs = [(wall(run, tmp), wall(BASELINE, tmp)) for _ in range(args.pairs)]
        wall([sys.executable, "-m", "qauv.cli", "run", "--stop-time", "0.01", "--out", str(tmp / "warm")],
             tmp)  # this installation's FMUs, for the split
        split = subprocess.run([sys.executable, "-c", SPLIT, str(tmp / "split")], cwd=tmp, check=True,
                               capture_output=True, text=True).stdout
    runs, imports = zip(*pairs)
    print(f"{args.pairs} pairs in turn, median wall time:")
    print(f"  qauv run (600 s, five figures)            {statistics.median(runs):.2f} s")
    print(f"  python -c 'import numpy, fmpy, matplotlib.pyplot'  {statistics.median(imports):.2f} s")
    print(f"  ratio (median of the pairs' ratios)       {statistics.median(r / i for r, i in pairs):.2f}")
    print("split of one run in one process (s):")
    for line in split.splitlines():
        if line.startswith("split "):  # the figures' "wrote ..." lines are not
            name, seconds = line.removeprefix("split ").rsplit(": ", 1)
            print(f"  {name:38} {float(seconds):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
