"""Controller FMUs that misbehave in fmi2DoStep from a time on, as a hostile contestant would: the example
controller of examples/own_controller/ with one fault added, built by pythonfmu's own builder.

Faults (`FAULTS`): `hang` sleeps for an hour, `crash` ends its process (os._exit(3)), `segfault` reads
address 0 (SIGSEGV), `raise` raises,
`nan` outputs F1 = NaN, `memory` lowers its process's address-space limit to 256 MiB above what it uses
and allocates until that limit is met (a MemoryError, with no harm to the machine).
"""
import shutil
import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "own_controller" / "own_controller.py"

FAULTS = {
    "hang": "time.sleep(3600)",
    "crash": "os._exit(3)",
    "segfault": "ctypes.string_at(0)",
    "raise": "raise RuntimeError('the contestant gave up')",
    "nan": "self.command(current_time)\n            self.F1 = float('nan')\n            return True",
    "memory": "_exhaust_memory()",
}

_FAULTY = '''

import ctypes
import os
import resource
import time


def _exhaust_memory():
    """Allocate until this process's address space (its use now + 256 MiB) is full: a MemoryError."""
    with open("/proc/self/status") as status:
        used = next(int(line.split()[1]) * 1024 for line in status if line.startswith("VmSize:"))
    resource.setrlimit(resource.RLIMIT_AS, (used + (256 << 20), resource.getrlimit(resource.RLIMIT_AS)[1]))
    blocks = []
    while True:
        blocks.append(bytearray(16 << 20))


class {name}(OwnController):
    """The example controller, with a fault in fmi2DoStep from t = {after} s on."""

    def do_step(self, current_time, step_size):
        if current_time >= {after}:
            {fault}
        return super().do_step(current_time, step_size)
'''


def build_hostile(fault, folder, after=0.05):
    """Build <Fault>Controller.fmu with the fault `fault` (a key of FAULTS) from t = `after` s on; its path."""
    name = f"{fault.capitalize()}Controller"
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    script = folder / f"{name.lower()}.py"
    script.write_text(EXAMPLE.read_text() + _FAULTY.format(name=name, after=after, fault=FAULTS[fault]))
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", script.name], cwd=folder, check=True,
                   capture_output=True)
    shutil.rmtree(folder / "__pycache__", ignore_errors=True)
    return folder / f"{name}.fmu"
