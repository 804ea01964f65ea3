"""Our FMUs under random FMI call sequences and many cycles, each in a child process so that a crash is seen as
one (tests/fmu_fuzz.py, tests/fmu_leaks.py; docs/binding.md).

QAUV_FUZZ_EXAMPLES (default 40) sets the call sequences per FMU; QAUV_LEAK_CYCLES="INSTANCES,STATES"
(default 1000,10000) the cycles of the leak check, whose bound grows with them.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parents[1]
FMUS = ("plant_dir", "controller_dir", "ocean_dir", "standalone_ocean_dir")  # docs/standalone.md §5
#: Resident memory a cycle may add on average (bytes): a leaked slave or FMU state is kilobytes or more.
LEAK_PER_CYCLE = 100
#: Resident memory the allocator may add over any run of cycles (bytes).
LEAK_SLACK = 2 << 20


def run_child(script, *args, timeout=600):
    run = subprocess.run([sys.executable, str(HERE / script), *map(str, args)], capture_output=True, text=True,
                         timeout=timeout, cwd=HERE)
    assert run.returncode >= 0, f"{script} crashed (signal {-run.returncode}):\n{run.stderr[-3000:]}"
    assert run.returncode == 0, f"{script} failed:\n{run.stdout[-1500:]}\n{run.stderr[-4000:]}"
    return run.stdout


@pytest.mark.slow
@pytest.mark.parametrize("fmu", FMUS)
def test_random_call_sequences_get_the_statuses_of_the_state_machine(request, fmu):
    examples = int(os.environ.get("QAUV_FUZZ_EXAMPLES", "40"))
    out = run_child("fmu_fuzz.py", request.getfixturevalue(fmu), examples)
    assert f"{examples} call sequences" in out, out


@pytest.mark.slow
@pytest.mark.parametrize("fmu", FMUS)
def test_instantiate_free_and_state_cycles_keep_the_memory_they_use(request, fmu):
    instances, states = map(int, os.environ.get("QAUV_LEAK_CYCLES", "1000,10000").split(","))
    grown = json.loads(run_child("fmu_leaks.py", request.getfixturevalue(fmu), instances, states))
    assert grown["instances"] < LEAK_SLACK + LEAK_PER_CYCLE * instances, (fmu, instances, grown)
    assert grown["states"] < LEAK_SLACK + LEAK_PER_CYCLE * states, (fmu, states, grown)
