"""Benchmark: what one FMI call into the QAUV FMUs costs, beyond the model code.

    python benchmarks/fmi_calls.py [--calls N]

For each FMU (fmus/, built first when missing or stale) a C host with no
Python (benchmarks/fmi_calls.c, compiled here with cc) times N calls each of
fmi2SetReal and fmi2GetReal of 12 Real values and of fmi2DoStep. fmi2DoStep's overhead beyond
the model code is counted by callgrind in that host: every instruction of
fmi2DoStep less those of the calls into the compiled model code.
"""
import argparse
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import fmpy
from fmpy import extract, read_model_description

from qauv.cosim.commands.prebuild import build_stale
from qauv.fmus.packaging.compile import SUFFIX
from qauv.fmus.packaging.sources import SLAVES
from qauv.studies.scenario import fmu_folder, paper_system

HERE = Path(__file__).resolve().parent
#: A function of the model code in callgrind's listing: in an extension module of plant/ or controller/.
MODEL_CODE = re.compile(r"/(plant|controller)/\w+" + re.escape(SUFFIX))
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


def host_arguments(host, library, md, unzipdir, inputs, outputs, calls):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return [str(host), str(library), md.guid, (Path(unzipdir) / "resources").as_uri(), str(calls),
            ",".join(str(vr[n]) for n in inputs), ",".join(str(vr[n]) for n in outputs)]


def c_host_costs(host, library, md, unzipdir, inputs, outputs, calls):
    """{'set': ns, 'get': ns, 'step': ns} per call, timed in the C host."""
    run = subprocess.run(host_arguments(host, library, md, unzipdir, inputs, outputs, calls),
                         capture_output=True, text=True, check=True)
    return {kind: float(ns) for kind, ns in (line.split() for line in run.stdout.splitlines())}


def instructions(host, library, md, unzipdir, inputs, outputs, calls=2000):
    """(instructions per fmi2DoStep, of which in the model code), counted by callgrind in the C host.

    Only fmi2DoStep is counted (valgrind --toggle-collect; PYTHONHASHSEED fixed), repeatable whatever the
    machine's load; the model code is what its compiled modules (plant/, controller/) cost when called
    from outside them, callees included: what is left is the binding and the slave layer.
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", "--toggle-collect=fmi2DoStep", f"--callgrind-out-file={out}",
                        *host_arguments(host, library, md, unzipdir, inputs, outputs, calls)],
                       capture_output=True, check=True, env={**os.environ, "PYTHONHASHSEED": "0"})
        tree = subprocess.run(["callgrind_annotate", "--tree=caller", "--threshold=100", str(out)],
                              capture_output=True, text=True, check=True).stdout
    total = int(re.search(r"([\d,]+) \([\d.]+%\)\s+PROGRAM TOTALS", tree).group(1).replace(",", ""))
    model, callers = 0, []
    for line in tree.splitlines():  # a function's block: '<' lines (its callers, with the calls' cost), then '*' it
        entry = re.match(r"\s*([\d,]+) \([ \d.]+%\)\s+([<*>])\s+(.*)", line)
        if entry is None:
            callers = [] if not line.strip() else callers
        elif entry.group(2) == "<":
            callers.append((int(entry.group(1).replace(",", "")), entry.group(3)))
        elif entry.group(2) == "*":
            if MODEL_CODE.search(entry.group(3)):
                model += sum(cost for cost, caller in callers if not MODEL_CODE.search(caller))
            callers = []
    return total / calls, model / calls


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
        print(f"{'FMU':16} {'set':>6} {'get':>6} {'doStep':>8}   beyond the model: {'instructions':>12} {'ns':>6}")
        for name in SLAVES:
            if name not in TRANSFERS:
                continue
            inputs, outputs = TRANSFERS[name]
            unzipdir = extract(str(fmu_folder() / f"{name}.fmu"), unzipdir=tmp / name)
            md = read_model_description(unzipdir)
            library = Path(unzipdir) / "binaries" / "linux64" / f"{name}.so"
            costs = c_host_costs(host, library, md, unzipdir, inputs, outputs, args.calls)
            overhead = ""
            if not args.no_instructions and shutil.which("valgrind"):
                total, model = instructions(host, library, md, unzipdir, inputs, outputs)
                overhead = f"{total - model:12.0f} {(total - model) * costs['step'] / total:6.0f}"
            print(f"{name:16} {costs['set']:6.0f} {costs['get']:6.0f} {costs['step']:8.0f}                     "
                  f"{overhead}")
            shutil.rmtree(unzipdir)
    print("set, get, doStep: ns per call in the C host (set/get of 12 Real values; the plant's set: its 4 inputs;\n"
          "each doStep after a set of its inputs, one changed).\n"
          "beyond the model: what fmi2DoStep costs besides the model code (its compiled modules and their callees):\n"
          "the binding and the slave layer, as instructions counted by callgrind in the C host and as ns at\n"
          "the C host's ns per instruction of fmi2DoStep")


if __name__ == "__main__":
    main()
