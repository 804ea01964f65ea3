"""Benchmark: the paper's spiral paced at real time, directly and through QAUVBridge.fmu and `qauv serve-controller`.

    python benchmarks/realtime.py [--stop-time S] [--factor F] [--deadline D]

Prints, on the machine it names (with its load average, which matters here):
1. the direct closed loop (plant and controller FMUs in the master), paced at
   F times real time for S s (default 60 s at 0.01 s): mean and worst lateness
   of a step, overruns, the achieved real-time factor;
2. the same loop with the controller in a second process (`qauv serve-controller`
   on 127.0.0.1, the bridge's deadline D, default 5 ms): the same pacing figures,
   the bridge's missed deadlines and the round trip of its replies (mean, 99th
   percentile, worst);
3. whether the two runs' states agree bit for bit (they do when no deadline was
   missed: the same controller on the same numbers).
The FMUs are those of the FMU folder (qauv.fmus.packaging.cache), built first when missing.
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from machine import describe

from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.engine.master import Master
from qauv.cosim.engine.plan import make_plan
from qauv.cosim.engine.realtime import Pacer, summary
from qauv.cosim.engine.results import read_result
from qauv.cosim.engine.system import Component
from qauv.fmus.packaging.build import build_fmu
from qauv.studies.scenario import fmu_folder, paper_system


def paced(system, factor, out):
    """Run `system` paced into out/result.csv; (the pacing statistics, the rows)."""
    out.mkdir(parents=True, exist_ok=True)
    master = Master(make_plan(system))
    master.pacer = Pacer(factor)
    master.run(out / "result.csv")
    return json.loads((out / "run.json").read_text())["realtime"], read_result(out / "result.csv")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--stop-time", type=float, default=60.0, help="simulated s (default 60)")
    parser.add_argument("--factor", type=float, default=1.0, help="real-time factor (default 1)")
    parser.add_argument("--deadline", type=float, default=0.005, help="the bridge's deadline in s (default 0.005)")
    args = parser.parse_args(argv)
    system = paper_system(stop_time=args.stop_time)
    build_stale(system)
    bridge = fmu_folder() / "QAUVBridge.fmu"
    if not bridge.exists():
        build_fmu("QAUVBridge", bridge.parent)
    print(f"machine: {describe()}")
    with tempfile.TemporaryDirectory(prefix="qauv_realtime_") as tmp:
        stats, direct = paced(system, args.factor, Path(tmp) / "direct")
        print(f"1. direct loop, {args.stop_time:g} s: {summary(stats)}")
        peer = subprocess.Popen([sys.executable, "-m", "qauv.cli", "serve-controller", "--bind", "127.0.0.1:0",
                                 "--once"], stdout=subprocess.PIPE, text=True)
        port = int(peer.stdout.readline().rsplit(":", 1)[1])
        system.components = [c if c.name == "plant" else
                             Component("controller", bridge, {"peer_port": port, "deadline": args.deadline})
                             for c in system.components]
        try:
            stats, bridged = paced(system, args.factor, Path(tmp) / "bridged")
        finally:
            peer.communicate(timeout=60)
        missed = int(bridged["controller.missed"][-1])
        fresh = np.diff(bridged["controller.applied"]) > 0  # the steps whose reply was applied
        trip = 1e3 * bridged["controller.round_trip"][1:][fresh]
        print(f"2. through the bridge and serve-controller (deadline {1e3 * args.deadline:g} ms): {summary(stats)}")
        print(f"   missed deadlines {missed} of {len(bridged.time)} requests; round trip of the applied replies: "
              f"mean {trip.mean():.3f} ms, 99th percentile {np.percentile(trip, 99):.3f} ms, worst {trip.max():.3f} ms")
        states = [c for c in direct.names if c.startswith("plant.")]
        same = all(np.array_equal(direct[c], bridged[c]) for c in states)
        print(f"3. the plant's rows of the two runs are {'equal bit for bit' if same else 'not equal'}"
              + ("" if same or not missed else f": {missed} steps held the last command"))


if __name__ == "__main__":
    main()
