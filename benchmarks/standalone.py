"""Benchmark: the size of each standalone FMU and the start-up cost of its fmi2Instantiate (docs/standalone.md §6).

    python benchmarks/standalone.py [--repeat N] [--out DIR]

Builds QAUVPlant, QAUVController and OceanCurrent, normal and standalone, into DIR (a temporary folder by
default), then prints:
1. each FMU's size (the .fmu file and what it unpacks to), normal and standalone, and the share of the
   standalone one taken by libpython, the standard-library zip and lib-dynload;
2. the wall time of the first fmi2Instantiate (the loader's load included: dlopen or dlmopen, the CPython
   start of a standalone FMU) and of a second one, best of N fresh processes, in two hosts: the
   standard-library ctypes host (qauv.fmus.packaging.ctypes_host) in this CPython, where a normal FMU shares the
   host's interpreter, and the C host of tests/c_host (no Python in the process: a normal FMU starts
   the system's CPython, a standalone one its own).
"""
import argparse
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from qauv.fmus.packaging.build import build_fmu
from qauv.fmus.packaging.ctypes_host import model_description
from qauv.fmus.packaging.standalone import HOME

NAMES = ("QAUVPlant", "QAUVController", "OceanCurrent")
ROOT = Path(__file__).resolve().parent.parent
C_HOST = ROOT / "tests" / "c_host" / "fmu_host.c"

#: One process: load the FMU, time its first and second fmi2Instantiate (s), print both.
PROBE = """
import sys, time
sys.path.insert(0, sys.argv[1])
import ctypes_host
start = time.perf_counter()
fmu = ctypes_host.FMU(sys.argv[2])
first = fmu.instantiate("first")
middle = time.perf_counter()
second = fmu.instantiate("second")
end = time.perf_counter()
fmu.free(first)
fmu.free(second)
print(middle - start, end - middle)
"""


def megabytes(n):
    return f"{n / 2**20:6.2f} MB"


def sizes(fmu):
    """(the .fmu file's size, its unpacked size, {part: unpacked size}) in bytes."""
    with zipfile.ZipFile(fmu) as zf:
        items = zf.infolist()
    parts = {"libpython": sum(i.file_size for i in items if "/libpython" in i.filename),
             "stdlib zip": sum(i.file_size for i in items if i.filename.endswith(".zip")),
             "lib-dynload": sum(i.file_size for i in items if i.filename.startswith(f"{HOME}/lib-dynload/"))}
    return fmu.stat().st_size, sum(i.file_size for i in items), parts


def ctypes_instantiate(unzipdir, repeat):
    """Best of `repeat` processes of this CPython: (first, second) fmi2Instantiate in s, load included."""
    folder = Path(sys.modules["qauv.fmus.packaging.ctypes_host"].__file__).parent
    runs = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, "-c", PROBE, str(folder), str(unzipdir)], capture_output=True,
                             text=True, check=True)
        runs.append(tuple(float(v) for v in out.stdout.split()))
    return min(r[0] for r in runs), min(r[1] for r in runs)


def c_host(folder):
    """The C host of tests/c_host, compiled into `folder` (None without a C compiler)."""
    import fmpy

    compiler = shutil.which(os.environ.get("CC", "cc"))
    if compiler is None:
        return None
    binary = folder / "fmu_host"
    subprocess.run([compiler, "-std=c99", "-O1", f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(C_HOST),
                    "-o", str(binary), "-ldl"], check=True)
    return binary


def c_host_run(host, unzipdir, repeat):
    """Best of `repeat` wall times (s) of the C host's whole run of 0 steps: load, instantiate, initialize, free."""
    import time

    guid = model_description(str(unzipdir))[0]
    identifier = model_description(str(unzipdir))[1]
    command = [str(host), str(Path(unzipdir) / "binaries" / "linux64" / f"{identifier}.so"), guid,
               (Path(unzipdir) / "resources").as_uri(), "0", "0.01", "0"]
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env=env)
        best = min(best, time.perf_counter() - start)
    return best


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="fresh processes per figure (best of)")
    parser.add_argument("--out", type=Path, default=None, help="folder of the FMUs (default: a temporary one)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="qauv_bench_standalone_") as tmp:
        out = args.out or Path(tmp)
        print(f"machine: {platform.node()}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}; "
              f"CPython {platform.python_version()}")
        built = {}
        for name in NAMES:
            for standalone in (False, True):
                folder = out / ("standalone" if standalone else "normal")
                fmu = build_fmu(name, folder, standalone=standalone)
                unzipdir = Path(tmp) / folder.name / name
                with zipfile.ZipFile(fmu) as zf:
                    zf.extractall(unzipdir)
                built[name, standalone] = fmu, unzipdir
        print("\n1. sizes (.fmu file, unpacked; standalone: libpython, stdlib zip, lib-dynload unpacked)")
        for name in NAMES:
            normal, own = sizes(built[name, False][0]), sizes(built[name, True][0])
            parts = ", ".join(f"{k} {megabytes(v)}" for k, v in own[2].items())
            print(f"   {name:15s} normal {megabytes(normal[0])} ({megabytes(normal[1])} unpacked); "
                  f"standalone {megabytes(own[0])} ({megabytes(own[1])} unpacked: {parts})")
        print(f"\n2. fmi2Instantiate, best of {args.repeat} fresh processes (ms): first (loader loaded on the way) "
              "and second")
        host = c_host(Path(tmp))
        for name in NAMES:
            figures = []
            for standalone in (False, True):
                first, second = ctypes_instantiate(built[name, standalone][1], args.repeat)
                figures.append(f"{'standalone' if standalone else 'normal'} {first * 1e3:7.1f} / {second * 1e3:5.2f}")
            print(f"   {name:15s} ctypes host in CPython {platform.python_version()}: {'; '.join(figures)}")
        if host is not None:
            print(f"\n   C host (no Python in the process), whole run of 0 steps, best of {args.repeat} (ms)")
            for name in NAMES:
                normal, own = (c_host_run(host, built[name, s][1], args.repeat) for s in (False, True))
                print(f"   {name:15s} normal {normal * 1e3:7.1f}; standalone {own * 1e3:7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
