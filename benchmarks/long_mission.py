"""Benchmark: a mission of hours as `qauv run` runs it with a coarse output grid: peak memory, cost per simulated hour.

    python benchmarks/long_mission.py [--hours 24] [--short-hours 1] [--output-interval 1] [--repeat 2] [--command]

Runs the paper's closed loop at its 0.01-s step (8.64 million steps for 24 h)
under the master as `qauv run --output-interval S` runs it: the FMUs from their
extracted copies in the user cache, result.csv every S seconds (its writer
process beside the master), the figures' decimated data and the tracking
summary from every step (qauv.studies.run.report.Observations).
The missions run in the order short, long, short, long, ..., short (--repeat
long ones, each between two short ones), each in a fresh process; prints,
with the machine's name and per mission its figures:
1. the peak resident memory of the master's process and of the result.csv
   writer (ru_maxrss), target <= 300 MB;
2. the master's CPU time per simulated hour (CPU time, not wall time: on a
   shared machine the wall time follows the load), of each long mission over
   that of the two short ones that bracket it (their mean), the median of
   those ratios, target within 10 %;
   the same of the steps alone (from the end of the first chunk: the short
   missions carry the fixed cost of loading and initialization over fewer
   hours), and within the long mission the CPU time of its first and of its
   last hour;
3. with --command, the whole `qauv run --stop-time <long> --output-interval S`
   as a command (figures included): its wall time and the peak memory of its
   largest process.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import describe

#: Run in a process of its own: one mission, printing its figures as JSON.
MISSION = """
import json, resource, sys, time
from pathlib import Path
from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.commands.prebuild import build_stale
from qauv.fmus.packaging.cache import cache_root
from qauv.studies.run.report import Observations
from qauv.studies.scenario import paper_system

hours, interval, out = float(sys.argv[1]), float(sys.argv[2]), Path(sys.argv[3])
system = paper_system(stop_time=3600 * hours)
build_stale(system)
plan = make_plan(system)
unpacked = ExtractedFMUs(cache_root() / "extracted").unpacked(plan)  # as qauv run: the FMUs' extracted copies
observed = Observations(plan)
marks = []  # (simulated s, CPU s of this process) after each chunk
cpu0 = time.process_time()
run = Master(plan).run(out / "result.csv", lambda f: marks.append((f * 3600 * hours, time.process_time() - cpu0)),
                       output_interval=interval, observers=observed.factories(), unpacked=unpacked)
cpu = time.process_time() - cpu0
hour = [c for s, c in marks if s <= 3600 + 1e-6][-1], [c for s, c in marks if s >= 3600 * (hours - 1) - 1e-6][0]
(s0, c0), (s1, c1) = marks[0], marks[-1]  # the steps alone: from the end of the first chunk to the end
print(json.dumps({"cpu": cpu, "wall": run.wall_time, "stepping": (c1 - c0) / (s1 - s0) * 3600,
                  "first_hour": hour[0], "last_hour": cpu - hour[1],
                  "rss_self": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "rss_writer": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,
                  "summary": observed.summary.tracking().steady_error}))
"""




def mission(hours, interval, out):
    """The figures of one mission run in a fresh process (MISSION), with the rows of its result.csv."""
    out.mkdir()
    text = subprocess.run([sys.executable, "-c", MISSION, f"{hours:g}", f"{interval:g}", str(out)],
                          capture_output=True, text=True, check=True).stdout
    with open(out / "result.csv", "rb") as f:
        rows = sum(1 for _ in f) - 1
    return {**json.loads(text.splitlines()[-1]), "rows": rows}


def command(hours, interval, out):
    """(wall s, peak RSS MB of the largest process) of the whole qauv run."""
    before = time.perf_counter()
    process = subprocess.Popen([sys.executable, "-m", "qauv.cli", "run", "--stop-time", f"{3600 * hours:g}",
                                "--output-interval", f"{interval:g}", "--out", str(out)],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    if process.returncode != 0 or json.loads((out / "run.json").read_text())["ended"] != "stop time":
        sys.exit(f"qauv run of {hours:g} h failed (exit code {process.returncode})")
    return time.perf_counter() - before, usage.ru_maxrss / 1024  # the command and its children, waited for


def listed(values, digits):
    """The numbers `values` as text, `digits` after the point, comma-separated."""
    return ", ".join(f"{v:.{digits}f}" for v in values)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hours", type=float, default=24.0, help="the long mission (h; default 24)")
    parser.add_argument("--short-hours", type=float, default=1.0, help="the short mission (h; default 1)")
    parser.add_argument("--output-interval", type=float, default=1.0, help="result.csv's grid (s; default 1)")
    parser.add_argument("--repeat", type=int, default=2, help="long missions, each between two short ones (default 2)")
    parser.add_argument("--command", action="store_true", help="also time the whole qauv run of the long mission")
    args = parser.parse_args(argv)
    print(f"machine: {describe()}")
    runs = []
    with tempfile.TemporaryDirectory(prefix="qauv_long_mission_") as tmp:
        for k, hours in enumerate([args.short_hours] + [args.hours, args.short_hours] * args.repeat):
            r = mission(hours, args.output_interval, Path(tmp) / str(k))
            runs.append(r)
            print(f"{hours:g}-h mission ({round(hours * 360000)} steps, {r['rows']} rows of result.csv): master "
                  f"{r['cpu']:.1f} s CPU ({r['cpu'] / hours:.2f} s per simulated hour), {r['wall']:.1f} s wall; "
                  f"peak RSS: master {r['rss_self']:.0f} MB, result.csv writer {r['rss_writer']:.0f} MB; "
                  f"steady-state error {r['summary']:.3f} m")
        shorts, longs = runs[0::2], runs[1::2]

        def bracketed(key, longer):
            """Each long mission's figure `key`, over `longer` (how many times longer the long mission is, for a
            total; 1 for a figure per hour), over the mean of its two short neighbours'."""
            return [longs[i][key] / longer / ((shorts[i][key] + shorts[i + 1][key]) / 2) for i in range(len(longs))]

        ratios = bracketed("cpu", args.hours / args.short_hours)
        stepping = bracketed("stepping", 1.0)  # already per simulated hour
        ratio = statistics.median(ratios)
        print(f"CPU per simulated hour, {args.hours:g} h / {args.short_hours:g} h: {ratio:.3f}, the median of "
              f"{listed(ratios, 3)} (target within 10 %: {'yes' if abs(ratio - 1) <= 0.1 else 'NO'}); of the "
              f"steps alone (loading and the first chunk left out): {statistics.median(stepping):.3f}; in the "
              f"{args.hours:g}-h missions, their first hour {listed([r['first_hour'] for r in longs], 2)} s CPU, "
              f"their last {listed([r['last_hour'] for r in longs], 2)} s")
        if args.command:
            wall, peak = command(args.hours, args.output_interval, Path(tmp) / "command")
            print(f"qauv run --stop-time {3600 * args.hours:g} --output-interval {args.output_interval:g}: "
                  f"{wall:.1f} s wall; peak RSS of its largest process {peak:.0f} MB")
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return 0


if __name__ == "__main__":
    sys.exit(main())
