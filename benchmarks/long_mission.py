"""Benchmark: a mission of hours under `qauv run` with a coarse output grid: peak memory and cost per simulated hour.

    python benchmarks/long_mission.py [--hours 24] [--short-hours 1] [--output-interval 1]

Runs `qauv run --stop-time <hours> --output-interval S` (the paper's closed
loop at its 0.01-s step: 8.64 million steps for 24 h, result.csv every S
seconds, the summary and the figures from every step) as a command, in the
order short, long, short, and prints, with the machine's name:
1. the peak resident memory of the largest process of each command (the
   master, the result.csv writer or the figure worker: ru_maxrss), target
   <= 300 MB for the long one;
2. the master's wall time (run.json's wall_time_s) and the command's, and the
   cost per simulated hour of the long run over that of the short runs (their
   mean: they bracket the long one in time), target within 10 %.
A loaded machine changes the figures from minute to minute: compare them
within one run of this script.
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


def machine():
    """The CPU model, the number of CPUs and the Python version."""
    model = next((line.partition(":")[2].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                  if line.startswith("model name")), "unknown CPU")
    return f"{model}, {os.cpu_count()} CPUs, CPython {sys.version.split()[0]}"


def mission(hours, interval, out):
    """(peak RSS in MB of the command's largest process, master's wall s, command's wall s, rows of result.csv)."""
    before = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "qauv.cli", "run", "--stop-time", f"{3600 * hours:g}",
                                "--output-interval", f"{interval:g}", "--out", str(out)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, _, usage = os.wait4(process.pid, 0)
    process.returncode = 0
    error = process.stderr.read().decode()
    process.stderr.close()
    command = time.perf_counter() - before
    info = json.loads((out / "run.json").read_text())
    if info["ended"] != "stop time":
        sys.exit(f"the {hours:g}-h mission did not reach its stop time: {info['ended']}\n{error}")
    with open(out / "result.csv", "rb") as f:
        rows = sum(1 for _ in f) - 1
    # the largest of the command and its children (writer, figure worker), each waited for by its parent
    peak = max(usage.ru_maxrss, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss) / 1024
    return peak, info["wall_time_s"], command, rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hours", type=float, default=24.0, help="the long mission (h; default 24)")
    parser.add_argument("--short-hours", type=float, default=1.0, help="the short mission (h; default 1)")
    parser.add_argument("--output-interval", type=float, default=1.0, help="result.csv's grid (s; default 1)")
    args = parser.parse_args(argv)
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.1f} at the start")
    runs = []
    with tempfile.TemporaryDirectory(prefix="qauv_long_mission_") as tmp:
        for k, hours in enumerate((args.short_hours, args.hours, args.short_hours)):
            peak, wall, command, rows = mission(hours, args.output_interval, Path(tmp) / str(k))
            runs.append((hours, wall))
            print(f"{hours:g}-h mission ({round(hours * 360000)} steps, {rows} rows of result.csv): master "
                  f"{wall:.1f} s wall ({wall / hours:.2f} s per simulated hour), command {command:.1f} s; "
                  f"peak RSS {peak:.0f} MB (largest process so far)")
    short = (runs[0][1] / runs[0][0] + runs[2][1] / runs[2][0]) / 2
    long = runs[1][1] / runs[1][0]
    print(f"cost per simulated hour, {args.hours:g} h / {args.short_hours:g} h: {long / short:.3f} "
          f"(target within 10 %: {'yes' if abs(long / short - 1) <= 0.1 else 'NO'}); "
          f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
