"""The machine a benchmark's figures come from, printed with them: its CPU, load and Python."""
import os
import sys
from pathlib import Path


def describe():
    """The CPU model, the number of CPUs, the load average over the last minute and the Python version."""
    cpuinfo = Path("/proc/cpuinfo")
    lines = cpuinfo.read_text().splitlines() if cpuinfo.exists() else []
    model = next((line.partition(":")[2].strip() for line in lines if line.startswith("model name")), "unknown CPU")
    return (f"{model}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}, "
            f"{sys.implementation.name.replace('cpython', 'CPython')} {sys.version.split()[0]}")
