"""Benchmark: what one FMI call into the QAUV FMUs costs, beyond the model code.

    python benchmarks/fmi_calls.py [--calls N]

For each FMU (fmus/, built first when missing or stale) a C host with no
Python (benchmarks/fmi_calls.c, compiled here with cc) times N calls each of
fmi2SetReal and fmi2GetReal of 12 Real values and of fmi2DoStep. fmi2DoStep's overhead beyond
the model code is measured on one instance in this process, stepped through
fmi2DoStep (ctypes) and through its slave's `do_step` directly, less the cost
of a no-op ctypes call (what a Python host such as the master pays per call).
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import fmpy
from fmpy import extract, read_model_description

from qauv.cosim.studies.prebuild import build_stale
from qauv.cosim.studies.scenario import FMU_DIR, paper_system
from qauv.fmus.build import SLAVES

HERE = Path(__file__).resolve().parent
STATES = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
#: (Real inputs set, 12 Real outputs read) of each FMU.
TRANSFERS = {"QAUVController": (STATES, ("F1", "F2", "F3", "F4", "x_ref", "y_ref", "z_ref", "psi_ref", "e_x", "e_y",
                                         "e_z", "z1_1")),
             "QAUVPlant": (("F1", "F2", "F3", "F4"), STATES)}


def compile_host(tmp):
    binary = tmp / "fmi_calls"
    subprocess.run(["cc", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(HERE / "fmi_calls.c"),
                    "-o", str(binary), "-ldl"], check=True)
    return binary


def c_host_costs(host, unzipdir, md, inputs, outputs, calls):
    """{'set': ns, 'get': ns, 'step': ns} per call, timed in the C host."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    library = Path(unzipdir) / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
    run = subprocess.run([str(host), str(library), md.guid, (Path(unzipdir) / "resources").as_uri(), str(calls),
                          ",".join(str(vr[n]) for n in inputs), ",".join(str(vr[n]) for n in outputs)],
                         capture_output=True, text=True, check=True)
    return {kind: float(ns) for kind, ns in (line.split() for line in run.stdout.splitlines())}


#: Child of `instructions`: N steps of one instance through ROUTE (ctypes | direct | noop).
ROUTE = """
import ctypes, gc, sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
unzipdir, name, route, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
md = read_model_description(unzipdir)
fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=name, instanceName="route")
fmu.instantiate(); fmu.setupExperiment(startTime=0.0); fmu.enterInitializationMode(); fmu.exitInitializationMode()
step, get = fmu.dll.fmi2DoStep, fmu.dll.fmi2GetReal
step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
get.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
slave = next(o for o in gc.get_objects() if type(o).__name__ == name and getattr(o, "instance_name", "") == "route")
c = fmu.component
if route == "ctypes":
    for k in range(n):
        step(c, 0.01 * k, 0.01, 1)
elif route == "direct":
    for k in range(n):
        slave.do_step(0.01 * k, 0.01)
else:
    for k in range(n):
        get(c, None, 0, None)
"""


def instructions(unzipdir, name, tmp, n=2000):
    """{route: instructions per call} counted by callgrind (repeatable whatever the machine's load).

    One instance in a Python host stepped n times through fmi2DoStep (ctypes) and through its
    slave's do_step directly (the slave object is found among the live objects), and n no-op
    fmi2GetReal calls (n = 0 values) through ctypes: the host's own cost of a call. A run of 0
    calls is subtracted from each; PYTHONHASHSEED is fixed so that the runs differ by the calls only.
    """
    script = tmp / "route.py"
    script.write_text(ROUTE)

    def count(route, calls):
        run = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable,
                              str(script), str(unzipdir), name, route, str(calls)], capture_output=True, text=True,
                             env={**os.environ, "PYTHONHASHSEED": "0"})
        return int(re.search(r"Collected : (\d+)", run.stderr).group(1))

    return {route: (count(route, n) - count(route, 0)) / n for route in ("ctypes", "direct", "noop")}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=100_000, help="calls timed per function (default 100000)")
    parser.add_argument("--no-instructions", action="store_true", help="skip the callgrind instruction counts")
    args = parser.parse_args(argv)
    build_stale(paper_system())
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        host = compile_host(tmp)
        print(f"{args.calls} calls each; ns per call")
        print(f"{'FMU':16} {'set':>6} {'get':>6} {'doStep':>8}   binding: {'instructions':>12} {'ns':>6}")
        for name in SLAVES:
            if name not in TRANSFERS:
                continue
            inputs, outputs = TRANSFERS[name]
            unzipdir = extract(str(FMU_DIR / f"{name}.fmu"), unzipdir=tmp / name)
            md = read_model_description(unzipdir)
            costs = c_host_costs(host, unzipdir, md, inputs, outputs, args.calls)
            overhead = ""
            if not args.no_instructions and shutil.which("valgrind"):
                counts = instructions(unzipdir, name, tmp)
                extra = counts["ctypes"] - counts["direct"] - counts["noop"]
                overhead = f"{extra:12.0f} {extra * costs['step'] / counts['ctypes']:6.0f}"
            print(f"{name:16} {costs['set']:6.0f} {costs['get']:6.0f} {costs['step']:8.0f}            {overhead}")
            shutil.rmtree(unzipdir)
    print("set, get, doStep: ns per call in the C host (set/get of 12 Real values; the plant's set: its 4 inputs).\n"
          "binding: what fmi2DoStep costs beyond the model code and the host's call, as instructions counted\n"
          "by callgrind (fmi2DoStep through ctypes - the slave's do_step called directly - a no-op ctypes call)\n"
          "and as ns at the C host's ns per instruction of fmi2DoStep")


if __name__ == "__main__":
    main()
