"""Outputs this user may not write and inputs it may not read (docs/commands.md, "Errors and exit codes"): one
line naming the file and the documented exit code, no traceback, what was written before kept.

A file is made unwritable as the file system does it for this user: for root, whom permission bits do not stop,
the immutable attribute (chattr +i, EPERM); for any other user its mode (EACCES). Unreadable inputs need a user
that permission bits stop: those tests are skipped under root.
"""
import json
import os
import re
import subprocess
import sys
from contextlib import contextmanager

import numpy as np
import pandas as pd
import pytest

QAUV = [sys.executable, "-m", "qauv.cli"]
ROOT = os.geteuid() == 0
UNWRITABLE = r"(Operation not permitted|Permission denied): this user may not write it; write elsewhere \(--out\) " \
             r"or change its permissions"


def qauv(*args):
    return subprocess.run([*QAUV, *args], capture_output=True, text=True, timeout=300)


def one_line(stderr):
    """The last line of stderr, with no traceback before it."""
    assert "Traceback" not in stderr, stderr
    return stderr.strip().splitlines()[-1]


@contextmanager
def unwritable(path):
    """`path` (an existing file) unwritable for this process for the block."""
    if ROOT:
        locked = subprocess.run(["chattr", "+i", str(path)], capture_output=True, text=True)
        if locked.returncode != 0:
            pytest.skip(f"chattr +i {path.name}: {locked.stderr.strip()} (root needs the immutable attribute)")
        try:
            yield
        finally:
            subprocess.run(["chattr", "-i", str(path)], check=True)
    else:
        path.chmod(0o444)
        try:
            yield
        finally:
            path.chmod(0o644)


@pytest.mark.parametrize("name, started", [("result.csv", False), ("run.json", False), ("run.mcap", True),
                                           ("animation.gif", True)])
def test_an_output_this_user_may_not_write_is_one_line_and_exit_code_4(workdir, name, started):
    """started: the file is written once the run has begun (the recording beside it, whose failure stops the run at
    its next block of rows, which may be the first; the animation after it), so result.csv holds the rows from 0 s
    and run.json says how the run ended."""
    (workdir / "out").mkdir()
    (workdir / "out" / name).write_text("an earlier file\n")
    with unwritable(workdir / "out" / name):
        run = qauv("run", "--stop-time", "0.5", "--out", "out", "--mcap", "--animate")
    assert run.returncode == 4, run.stderr
    line = one_line(run.stderr)
    assert re.fullmatch(rf"qauv run: out/{re.escape(name)}: {UNWRITABLE}", line), line
    assert (workdir / "out" / name).read_text() == "an earlier file\n"
    if started:  # the rows from 0 s on, complete: all 51 after the run (the animation), else up to the failure
        frame = pd.read_csv(workdir / "out" / "result.csv")
        assert len(frame) == 51 if name == "animation.gif" else len(frame) >= 1
        np.testing.assert_allclose(frame["time"], 0.01 * np.arange(len(frame)), rtol=0, atol=1e-9)
        assert not frame.isna().any().any()
        ended = json.loads((workdir / "out" / "run.json").read_text())["ended"]
        assert ended == ("stop time" if name == "animation.gif" else f"failed: {line[len('qauv run: '):]}")


def test_a_sweeps_table_this_user_may_not_write_is_one_line_and_exit_code_4_and_kept(workdir):
    """The same sweep again, its cases.csv now unwritable: refused in one line, the table as it was."""
    (workdir / "s.toml").write_text('stop_time = 0.5\nstep = 0.01\n[grid]\n"controller.delta" = [0.1, -0.1]\n')
    assert qauv("sweep", "s.toml", "--out", "out", "--workers", "1").returncode == 0
    table = (workdir / "out" / "cases.csv").read_text()
    with unwritable(workdir / "out" / "cases.csv"):
        run = qauv("sweep", "s.toml", "--out", "out", "--workers", "1")
    assert run.returncode == 4, run.stderr
    assert re.fullmatch(rf"qauv sweep: out/cases\.csv: {UNWRITABLE}", one_line(run.stderr))
    assert (workdir / "out" / "cases.csv").read_text() == table


@pytest.mark.skipif(ROOT, reason="root reads every file: an unreadable input needs a user that permissions stop")
@pytest.mark.parametrize("command, name, message", [
    (["run", "system.toml"], "system.toml", r"system file system\.toml: Permission denied: expected a file this user "
                                            r"may read"),
    (["sweep", "system.toml"], "system.toml", r"sweep spec system\.toml: Permission denied"),
    (["run", "loop.ssp"], "loop.ssp", r"loop\.ssp: cannot read: Permission denied"),
    (["run", "fmus/QAUVPlant.fmu"], "fmus/QAUVPlant.fmu",
     r"fmus/QAUVPlant\.fmu: instance QAUVPlant: fmus/QAUVPlant\.fmu is not a readable FMU: .*Permission denied.*"),
])
def test_an_input_this_user_may_not_read_is_refused_in_one_line_with_exit_code_2(workdir, command, name, message):
    path = workdir / name
    if name == "loop.ssp":
        assert qauv("export", "--ssp", name).returncode == 0
    if not path.exists():
        path.write_text('[instances]\nplant = "fmus/QAUVPlant.fmu"\n')
    path.chmod(0)
    try:
        run = qauv(*command, "--out", "out")
    finally:
        path.chmod(0o644)
    assert run.returncode == 2, run.stderr
    line = one_line(run.stderr)
    assert re.fullmatch(rf"qauv {command[0]}: {message}", line), line
