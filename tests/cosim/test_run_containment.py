"""What `qauv run` does when its host is hostile (docs/commands.md, "Errors and exit codes"): a second run into
its folder, SIGTERM and SIGHUP, an FMU whose call never returns (in Python, and looping in C), one that
exhausts memory, one that ends the run's process (its own exit, a segfault), a result or a figure that does not fit
(a size-limited file: RLIMIT_FSIZE, EFBIG at the write; /dev/full, ENOSPC at the write), a run whose result
would not fit the free space, an FMU without a binary for this platform, a malformed --limit. Each is a real
`qauv` process given real signals: it ends within its limit, with one line and the documented exit code,
every finished row on disk and run.json saying how it ended."""
import json
import re
import resource
import signal
import subprocess
import sys
import threading
import time
import zipfile

import numpy as np
import pandas as pd
import pytest
from filelock import FileLock
from hostile_fmus import build_hostile

from qauv.cosim.commands.output import folder_lock
from qauv.errors import ConfigurationError

QAUV = [sys.executable, "-m", "qauv.cli"]
H = 0.01  # s, the default system's step


def qauv(*args, **kwargs):
    return subprocess.run([*QAUV, *args], capture_output=True, text=True, timeout=300, **kwargs)


def start(*args, **kwargs):
    return subprocess.Popen([*QAUV, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"{what} within {timeout} s"
        time.sleep(0.1)


def lines(path):
    return path.read_bytes().count(b"\n") if path.exists() else 0


def stop_with(run, signum, timeout=30):
    """Send `signum` to the running `run` and wait for it to end: (its stderr, seconds it took to end)."""
    run.send_signal(signum)
    signalled = time.monotonic()
    _, stderr = run.communicate(timeout=timeout)
    return stderr, time.monotonic() - signalled


def assert_steps_from_zero(result, n, every=1):
    """result.csv has n rows, a row every `every` steps from t = 0 (0, every H, 2 every H, ...), each complete."""
    frame = pd.read_csv(result)
    assert len(frame) == n
    np.testing.assert_allclose(frame["time"], every * H * np.arange(n), rtol=0, atol=1e-9)
    assert not frame.isna().any().any(), "every row complete"


def one_line(stderr):
    assert "Traceback" not in stderr, stderr
    return stderr.strip().splitlines()[-1]


@pytest.mark.parametrize("stop", [signal.SIGTERM, signal.SIGHUP])
def test_a_second_run_into_its_folder_is_refused_and_sigterm_and_sighup_stop_it_as_sigint(workdir, stop):
    # a row a second of simulated time: the unpaced run would write over 100 MB a second at every step
    first = start("run", "--stop-time", "100000", "--output-interval", "1", "--out", "out")
    try:
        wait_for(lambda: lines(workdir / "out" / "result.csv") > 30, 120, "the first run writes rows")
        second = qauv("run", "--stop-time", "1", "--out", "out")
        assert second.returncode == 2
        assert re.fullmatch(rf"qauv run: out is in use by another run \(pid {first.pid} of \S+ on \S+, since "
                            r"[-0-9: ]+ UTC\): wait for it to end or use another output folder",
                            one_line(second.stderr)), second.stderr
        stderr, _ = stop_with(first, stop)
    finally:
        first.kill()
        first.wait()
    assert first.returncode == 128 + stop == {signal.SIGTERM: 143, signal.SIGHUP: 129}[stop]
    assert one_line(stderr) == f"qauv run: interrupted ({stop.name})"
    info = json.loads((workdir / "out" / "run.json").read_text())
    assert info["ended"] == f"interrupted ({stop.name})"
    n = lines(workdir / "out" / "result.csv") - 1
    assert n % 10 == 1, "it stopped at the end of a chunk of 1,000 steps (10 rows)"
    assert_steps_from_zero(workdir / "out" / "result.csv", n, every=100)


@pytest.mark.parametrize("holder", [None, "", '{"pid": 1, "user": "u"}', "[1, 2]", '"a string"'])
def test_a_held_folder_whose_holder_is_not_recorded_is_refused_in_one_line(tmp_path, holder):
    """The holder file is missing (the holder has not yet written it), or not a holder's: the refusal says so."""
    if holder is not None:
        (tmp_path / ".run.holder").write_text(holder)
    held = FileLock(tmp_path / ".run.lock")
    with held, pytest.raises(ConfigurationError) as refused, folder_lock(tmp_path, "run"):
        pass
    assert str(refused.value) == (f"{tmp_path} is in use by another run (holder not yet recorded): wait for it to "
                                  "end or use another output folder")


def test_a_run_started_ignoring_sighup_as_under_nohup_goes_on_through_it(workdir):
    def ignore_sighup():
        signal.signal(signal.SIGHUP, signal.SIG_IGN)

    run = start("run", "--stop-time", "100000", "--output-interval", "1", "--out", "out", preexec_fn=ignore_sighup)
    try:
        wait_for(lambda: lines(workdir / "out" / "result.csv") > 30, 120, "the run writes rows")
        run.send_signal(signal.SIGHUP)
        time.sleep(3.0)  # past the watchdog's grace, were the signal the run's
        assert run.poll() is None, "still running after SIGHUP"
        before = lines(workdir / "out" / "result.csv")
        stderr, _ = stop_with(run, signal.SIGTERM)
    finally:
        run.kill()
        run.wait()
    assert run.returncode == 143 and one_line(stderr) == "qauv run: interrupted (SIGTERM)"
    assert lines(workdir / "out" / "result.csv") >= before


def test_ctrl_c_stops_a_run_whose_fmu_never_returns_with_every_row_so_far(workdir):
    hang = build_hostile("hang", workdir / "hostile", after=0.05)  # from t = 0.05 s its fmi2DoStep sleeps 1 h
    run = start("run", str(hang), "--stop-time", "10", "--step", f"{H:g}", "--out", "hung")
    try:
        wait_for(lambda: (workdir / "hung" / "run.json").exists(), 120, "the run starts")
        time.sleep(2.0)  # inside the step at t = 0.05 s by now
        stderr, took = stop_with(run, signal.SIGINT)
    finally:
        run.kill()
        run.wait()
    assert run.returncode == 130, stderr
    assert one_line(stderr) == "qauv run: interrupted"
    from qauv.cosim.engine.interrupts import GRACE

    assert took < 2 * GRACE + 5.0, "the watchdog ended the FMU's call"
    assert json.loads((workdir / "hung" / "run.json").read_text())["ended"] == "interrupted (SIGINT)"
    assert_steps_from_zero(workdir / "hung" / "result.csv", 6)  # t = 0 ... 0.05 s: the rows before the hang


def spinning_fmu(folder, after):
    """tests/c_fmu_sources/simple_vehicle.c whose fmi2DoStep loops forever in C from t = `after` s on: no Python runs
    in it, so no signal handler can end the call."""
    from c_fmus import SOURCES, build_c_fmu

    source = (SOURCES / "simple_vehicle.c").read_text()
    step = "    v->steps++;\n    return fmi2OK;\n"
    assert source.count(step) == 1
    folder.mkdir(parents=True)
    spinning = folder / "simple_vehicle.c"
    spinning.write_text(source.replace(step, f"    if (t >= {after!r}) for (;;) {{}}\n{step}"))
    return build_c_fmu("simple_vehicle", folder, source=spinning)


def test_a_stop_signal_abandons_an_fmu_looping_in_c_with_the_rows_of_every_chunk_before(workdir):
    from qauv.cosim.engine.interrupts import GRACE

    fmu = spinning_fmu(workdir / "spin", after=15.0)  # in the second chunk of 1,000 steps of 0.01 s
    run = start("run", str(fmu), "--stop-time", "100", "--step", f"{H:g}", "--out", "spin")
    try:
        wait_for(lambda: lines(workdir / "spin" / "result.csv") > 1000, 120, "the first chunk is written")
        time.sleep(1.0)
        stderr, took = stop_with(run, signal.SIGTERM)
    finally:
        run.kill()
        run.wait()
    ended = (f"interrupted (SIGTERM): an FMU's call did not return within {2 * GRACE:g} s; the rows of the chunk of "
             "steps in progress are lost")
    assert run.returncode == 143 and one_line(stderr) == ended, stderr
    assert 2 * GRACE <= took < 2 * GRACE + 10.0
    assert json.loads((workdir / "spin" / "run.json").read_text())["ended"] == ended
    assert_steps_from_zero(workdir / "spin" / "result.csv", 1001)


def test_an_fmu_that_exhausts_memory_is_one_line_naming_the_memory_error_with_the_rows_before_it(workdir):
    memory = build_hostile("memory", workdir / "hostile", after=0.05)  # its own address space full at t = 0.05 s
    run = qauv("run", str(memory), "--stop-time", "1", "--step", f"{H:g}", "--out", "memory")
    assert run.returncode == 1, run.stderr
    line = one_line(run.stderr)
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert re.fullmatch(r"qauv run: MemoryController: fmi2DoStep at t = 0\.05 s returned fatal: .*; MemoryError: this "
                        r"process ran out of memory \(its address space reached \d+ MiB of its \d+ MiB limit\)", line)
    assert json.loads((workdir / "memory" / "run.json").read_text())["ended"] == f"failed: {line[len('qauv run: '):]}"
    assert_steps_from_zero(workdir / "memory" / "result.csv", 6)


@pytest.mark.parametrize("fault, ended", [("crash", "exited with code 3"), ("segfault", "was killed by SIGSEGV")])
def test_an_fmu_that_ends_the_runs_process_does_not_end_the_command(workdir, fault, ended):
    """From t = 12 s the FMU ends its process (os._exit(3), a segfault): the command says so in one line, exit
    code 1, result.csv holds the rows of the first chunk of 1,000 steps (to t = 10 s) and run.json says how it
    ended."""
    fmu = build_hostile(fault, workdir / "hostile", after=12.0)
    run = qauv("run", str(fmu), "--stop-time", "30", "--step", f"{H:g}", "--out", "out")
    assert run.returncode == 1, run.stderr
    line = one_line(run.stderr)
    assert line == f"qauv run: the run's process {ended} before the run ended: an FMU ended it (a crash, its own " \
                   "exit, or the system's memory killer); result.csv holds the rows up to t = 10 s (those of the " \
                   "chunk of steps in progress are lost)"
    assert_steps_from_zero(workdir / "out" / "result.csv", 1001)
    assert json.loads((workdir / "out" / "run.json").read_text())["ended"] == f"crashed: {line[len('qauv run: '):]}"
    again = qauv("run", "--stop-time", "0.05", "--out", "out")  # the folder's lock went with the crashed process
    assert again.returncode == 0, again.stderr


def limited(size):
    """preexec_fn: every file the command writes may grow to `size` bytes (CPython ignores SIGXFSZ: EFBIG)."""
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (size, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))


def test_a_result_that_does_not_fit_is_one_line_and_exit_code_4_with_the_rows_that_fit(workdir):
    run = qauv("run", "--stop-time", "2", "--out", "full", preexec_fn=limited(100 << 10))
    assert run.returncode == 4, run.stderr
    line = one_line(run.stderr)
    kept = re.fullmatch(r"qauv run: full/result\.csv: File too large; (\d+) rows on disk, the rest did not fit",
                        line)
    assert kept, line
    n = int(kept.group(1))
    assert 10 < n < 201, "part of the 201 rows"
    assert_steps_from_zero(workdir / "full" / "result.csv", n)
    assert json.loads((workdir / "full" / "run.json").read_text())["ended"] == f"failed: {line[len('qauv run: '):]}"
    assert not list((workdir / "full").glob("*.png"))


def test_figures_that_do_not_fit_are_one_line_and_exit_code_4_with_the_result_complete(workdir):
    run = qauv("run", "--stop-time", "0.5", "--out", "full", preexec_fn=limited(60 << 10))  # result.csv: ~42 kB
    assert run.returncode == 4, run.stderr
    assert re.fullmatch(r"qauv run: full/\w+\.png: File too large: the figure did not fit; free some space or "
                        r"write elsewhere \(--out\)", one_line(run.stderr)), run.stderr
    assert_steps_from_zero(workdir / "full" / "result.csv", 51)
    assert json.loads((workdir / "full" / "run.json").read_text())["ended"] == "stop time"
    assert all(p.stat().st_size < 60 << 10 for p in (workdir / "full").glob("*.png"))


def test_a_figure_on_a_full_device_is_an_output_error_naming_it(tmp_path):
    """path.png is a link to /dev/full, where every write is ENOSPC."""
    from matplotlib.figure import Figure

    from qauv.errors import OutputError
    from qauv.studies.figures.file import save_figure

    figure = Figure(figsize=(2, 2))
    figure.subplots().plot([0, 1], [1, 0])
    path = tmp_path / "path.png"
    path.symlink_to("/dev/full")
    with pytest.raises(OutputError, match=rf"^{path}: No space left on device: the figure did not fit"):
        save_figure(figure, path, 50)
    assert path.is_char_device(), "the device is left as it is"


def test_a_run_whose_result_would_not_fit_the_free_space_is_warned_about_before_it_starts(workdir):
    import shutil

    run = start("run", "--stop-time", "1e9", "--step", "1e-6", "--out", "big")
    guard = threading.Timer(300, run.kill)  # no warning would leave readline waiting on a run of 1e15 steps
    guard.start()
    try:
        warning = run.stderr.readline()
        wait_for(lambda: lines(workdir / "big" / "result.csv") > 1, 120, "the run starts")
        stderr, _ = stop_with(run, signal.SIGINT, timeout=60)
    finally:
        guard.cancel()
        run.kill()
        run.wait()
    rows = 10 ** 15 + 1
    with open(workdir / "big" / "result.csv") as header:
        columns = len(header.readline().split(","))  # as written
    match = re.fullmatch(rf"qauv run: warning: result\.csv would take about (\S+) GB \({rows:,} rows × {columns} "
                         r"columns × ~20 bytes\), more than the (\S+) GB free in big: the run stops where the disk is "
                         r"full \(exit code 4\); record fewer rows \(--output-interval\), a shorter --stop-time or a "
                         r"longer --step\n", warning)
    assert match, warning
    assert float(match.group(1)) == pytest.approx(rows * columns * 20 / 1e9, rel=1e-2)
    assert float(match.group(2)) == pytest.approx(shutil.disk_usage(workdir).free / 1e9, rel=0.05)
    assert run.returncode == 130, stderr
    assert json.loads((workdir / "big" / "run.json").read_text())["ended"] == "interrupted (SIGINT)"


@pytest.fixture
def no_binary(workdir):
    """QAUVController.fmu without its binaries for this platform (its other files as they are)."""
    from fmpy import platform

    path = workdir / "NoBinary.fmu"
    with zipfile.ZipFile(workdir / "fmus" / "QAUVController.fmu") as source, zipfile.ZipFile(path, "w") as target:
        for item in source.infolist():
            if not item.filename.startswith(f"binaries/{platform}/"):
                target.writestr(item, source.read(item))
    return path


def test_an_fmu_without_a_binary_for_this_platform_is_refused_before_anything_runs(workdir, no_binary):
    from fmpy import platform

    expected = (re.escape(f"NoBinary.fmu has no binary for this platform (binaries/{platform}/QAUVController.so); "
                          "it has ") + rf"(none|\w+(, \w+)*): rebuild or export it for {platform}")
    run = qauv("run", str(no_binary.name), "--stop-time", "1", "--out", "nb")
    assert run.returncode == 2
    assert re.fullmatch(rf"qauv run: .*{expected}", one_line(run.stderr)), run.stderr
    assert not (workdir / "nb" / "result.csv").exists()
    league = qauv("compare", "--controller", f"nb={no_binary.name}", "--quick", "--out", "league")
    assert league.returncode == 2
    assert re.fullmatch(rf"qauv compare: contestant nb: {expected}", one_line(league.stderr)), league.stderr
    assert not (workdir / "league").exists()


@pytest.mark.parametrize("table", ["a,b\n1,2\n", "speed,peak_thrust_zero_roll,peak_thrust_free_roll\n0.0,x,1\n",
                                   ""])
def test_a_malformed_limit_file_is_refused_before_any_case_runs(workdir, table):
    (workdir / "limit.csv").write_text(table)
    run = qauv("compare", "--controller", "type3=fmus/QAUVController.fmu:controller_type=3", "--quick",
               "--limit", "limit.csv", "--out", "league")
    assert run.returncode == 2, run.stderr
    assert one_line(run.stderr).startswith("qauv compare: --limit limit.csv: "), run.stderr
    assert not (workdir / "league" / "league.csv").exists()


def test_output_interval_records_every_kth_row_of_the_full_run_and_its_last(workdir):
    """The remedy the warning names: 2.05 s at 0.01 s, a row every 0.1 s, are the full run's rows 0, 10, ..., 200
    and 205, character for character."""
    assert qauv("run", "--stop-time", "2.05", "--out", "all").returncode == 0
    run = qauv("run", "--stop-time", "2.05", "--output-interval", "0.1", "--out", "some")
    assert run.returncode == 0, run.stderr
    every = (workdir / "all" / "result.csv").read_text().splitlines()
    some = (workdir / "some" / "result.csv").read_text().splitlines()
    assert some == [every[0]] + [every[1 + k] for k in [*range(0, 201, 10), 205]]
    info = json.loads((workdir / "some" / "run.json").read_text())
    assert info["output_interval"] == pytest.approx(0.1) and info["ended"] == "stop time"


def test_the_output_interval_is_a_whole_number_of_steps_and_sets_the_estimate():
    from types import SimpleNamespace

    from qauv.cosim.commands.output import BYTES_PER_CELL, result_size
    from qauv.cosim.engine.row_sinks import rows_per_output
    from qauv.errors import ConfigurationError

    assert rows_per_output(0.1, 0.01) == 10 and rows_per_output(0.01, 0.01) == 1
    for bad in (0.015, 0.0, -0.1, float("nan"), 0.001):
        with pytest.raises(ConfigurationError, match=rf"output interval = {bad!r} s: expected a positive whole "
                                                     r"multiple of the communication step 0\.01 s"):
            rows_per_output(bad, 0.01)
    plan = SimpleNamespace(n_steps=205, record=[None] * 47)
    assert result_size(plan) == (206, 48, 206 * 48 * BYTES_PER_CELL)
    assert result_size(plan, 10) == (22, 48, 22 * 48 * BYTES_PER_CELL)  # 0, 10, ..., 200 and 205
    assert result_size(SimpleNamespace(n_steps=200, record=[None] * 47), 10)[0] == 21
