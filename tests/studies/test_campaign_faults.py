"""Campaigns that survive faults, on real processes: an external `dask scheduler` and `dask worker`
processes on 127.0.0.1, a worker with two threads, a worker and the scheduler killed mid-sweep, two
runs into one folder, a scheduler without workers, SIGINT, a case that crashes its worker. Each ends with
every case accounted for and the metrics of an undisturbed run (docs/campaigns.md, "Fault model")."""
import json
import os
import re
import signal
import subprocess
import sys
import time
import warnings
from contextlib import contextmanager

import pandas as pd
import pytest

from qauv.studies.campaigns.sweep import run_sweep
from qauv.studies.campaigns.sweep_spec import load_spec
from qauv.studies.metrics import METRICS

STOP = 3.0  # s, short missions
#: 12 cases, enough for a fault to land mid-sweep
# Runs of 300 s (about 0.15 s each on an idle machine), so that a fault injected after the first row
# lands while cases remain: the tests that kill or interrupt mid-sweep need 0 < done < N.
SPEC = ('stop_time = 300.0\nstep = 0.01\n[grid]\n"controller.delta" = [0.1, -0.1]\n'
        '"controller.controller_type" = [1, 2, 3]\n"plant.BG_z" = [0.1, 0.2]\n')
N = 12
TIMEOUT = 240.0  # s, generous: the machine may be loaded


def wait_for(condition, what, timeout=TIMEOUT):
    """Poll `condition()` until it is true; fail naming `what` after `timeout` s."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.2)


def dask(*args, python=sys.executable, **kwargs):
    return subprocess.Popen([python, "-m", "dask", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, **kwargs)


@contextmanager
def processes():
    """Started processes, each killed at the end."""
    started = []
    try:
        yield started
    finally:
        for process in started:
            if process.poll() is None:
                process.kill()
            process.wait()


def start_scheduler(started, folder):
    """A `dask scheduler` on a free port of 127.0.0.1, no dashboard; its process and address."""
    info = folder / f"scheduler-{len(started)}.json"
    process = dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(info))
    started.append(process)
    wait_for(lambda: info.exists() and info.stat().st_size > 0, "the scheduler's address")
    wait_for(lambda: _address(info) is not None, "the scheduler's address")
    return process, _address(info)


def _address(info):
    try:
        return json.loads(info.read_text())["address"]
    except ValueError:
        return None


def start_worker(started, address, nthreads=1, python=sys.executable):
    """A `dask worker` process of the interpreter `python` (no nanny: killing it loses the worker) on 127.0.0.1, no
    dashboard."""
    process = dask("worker", address, "--nthreads", str(nthreads), "--no-nanny", "--host", "127.0.0.1",
                   "--no-dashboard", python=python)
    started.append(process)
    return process


def workers_of(address):
    """The number of workers the scheduler at `address` has (a worker of another CPython is counted, not warned of)."""
    from distributed import Client
    from distributed.versions import VersionMismatchWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VersionMismatchWarning)
        with Client(address, timeout=60) as client:
            return len(client.scheduler_info()["workers"])


def sweep(spec, out, *args):
    """`qauv sweep` as a process in a session of its own (as a terminal's foreground job), its output captured."""
    return subprocess.Popen([sys.executable, "-m", "qauv.cli", "sweep", str(spec), "--out", str(out), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def rows(out):
    """The number of rows in out/cases.csv (0 before it exists)."""
    path = out / "cases.csv"
    return max(0, len(path.read_text().splitlines()) - 1) if path.exists() else 0


def assert_accounted_and_equal(out, reference):
    """Every case exactly once, ok, with the metrics of the undisturbed run."""
    table = pd.read_csv(out / "cases.csv")
    assert sorted(table["case"]) == list(range(N)), "a case is missing or ran twice"
    assert (table["status"] == "ok").all(), table["status"].tolist()
    table = table.set_index("case").sort_index()
    for metric in METRICS:
        assert table[metric].tolist() == reference[metric].tolist(), metric


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "faults.toml"
    path.write_text(SPEC)
    return path


@pytest.fixture(scope="module")
def reference(spec_path, tmp_path_factory, plant_fmu, controller_fmu):
    """The undisturbed run: a LocalCluster of one single-threaded worker process."""
    out = tmp_path_factory.mktemp("reference")
    spec = load_spec(spec_path)
    spec.fmu_dir = plant_fmu.parent
    run_sweep(spec, out, workers=1)
    return pd.read_csv(out / "cases.csv").set_index("case").sort_index()


@pytest.fixture
def faults_dir(workdir, spec_path):
    """The working directory with the spec (its fmu_dir "fmus" is the workdir's freshly built FMUs)."""
    (workdir / "faults.toml").write_text(spec_path.read_text())
    return workdir


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_no_case_and_a_two_thread_worker_gives_the_same_numbers(faults_dir, reference):
    with processes() as started:
        _, address = start_scheduler(started, faults_dir)
        doomed = start_worker(started, address)
        start_worker(started, address, nthreads=2)
        wait_for(lambda: workers_of(address) == 2, "two workers")
        run = sweep(faults_dir / "faults.toml", faults_dir / "out", "--scheduler", address)
        wait_for(lambda: rows(faults_dir / "out") >= 1 or run.poll() is not None, "a first case")
        doomed.kill()
        out, err = run.communicate(timeout=TIMEOUT)
        assert run.returncode == 0, err
        assert out.splitlines()[-1] == f"{N} cases: {N} ok, 0 failed, 0 not run → {faults_dir / 'out' / 'cases.csv'}"
        assert_accounted_and_equal(faults_dir / "out", reference)
        # the two-thread worker alone, with the FMUs it has extracted: the same numbers again
        run = sweep(faults_dir / "faults.toml", faults_dir / "again", "--scheduler", address)
        assert run.wait(timeout=TIMEOUT) == 0, run.stderr.read()
        table = pd.read_csv(faults_dir / "again" / "cases.csv")
        assert table["worker"].nunique() == 1
        assert_accounted_and_equal(faults_dir / "again", reference)


@pytest.mark.slow
def test_a_scheduler_killed_mid_sweep_leaves_cases_not_run_that_a_new_scheduler_runs(faults_dir, reference):
    out = faults_dir / "out"
    with processes() as started:
        scheduler, address = start_scheduler(started, faults_dir)
        start_worker(started, address)
        run = sweep(faults_dir / "faults.toml", out, "--scheduler", address)
        wait_for(lambda: rows(out) >= 1 or run.poll() is not None, "a first case")
        scheduler.kill()
        _, err = run.communicate(timeout=TIMEOUT)
        done = rows(out)
        assert run.returncode == 3, err
        last = err.strip().splitlines()[-1]
        assert last.startswith(f"qauv sweep: {N} cases: {done} ok, 0 failed, {N - done} not run → {out / 'cases.csv'}")
        assert "run the same command" in last and 0 < done < N, last
        # the same command on a new scheduler runs the cases not run, and only those
        _, address = start_scheduler(started, faults_dir)
        start_worker(started, address)
        run = sweep(faults_dir / "faults.toml", out, "--scheduler", address)
        assert run.wait(timeout=TIMEOUT) == 0, run.stderr.read()
        assert_accounted_and_equal(out, reference)


@pytest.mark.slow
def test_a_second_run_into_the_same_folder_is_refused_naming_the_first(faults_dir, reference):
    out = faults_dir / "out"
    with processes() as started:
        _, address = start_scheduler(started, faults_dir)
        # the first run holds the folder while it waits for a worker, so the second surely meets it
        first = sweep(faults_dir / "faults.toml", out, "--scheduler", address, "--wait-workers", str(TIMEOUT))
        wait_for(lambda: (out / ".campaign.holder").exists() or first.poll() is not None, "the first run's lock")
        second = sweep(faults_dir / "faults.toml", out, "--scheduler", address)
        _, err = second.communicate(timeout=TIMEOUT)
        assert second.returncode == 2 and len(err.strip().splitlines()) == 1, err
        assert f"{out} is in use by another campaign (pid {first.pid} " in err, err
        assert first.poll() is None, "the first run ended before it had a worker"
        start_worker(started, address)
        _, err = first.communicate(timeout=TIMEOUT)
        assert first.returncode == 0, err
        assert_accounted_and_equal(out, reference)


@pytest.mark.slow
def test_sigint_is_one_line_keeps_every_row_and_the_same_command_resumes(faults_dir, reference):
    out = faults_dir / "out"
    run = sweep(faults_dir / "faults.toml", out, "--workers", "1")
    wait_for(lambda: rows(out) >= 1 or run.poll() is not None, "a first case")
    os.killpg(run.pid, signal.SIGINT)  # as Ctrl-C does: to the command and its local cluster's processes
    _, err = run.communicate(timeout=TIMEOUT)
    done = rows(out)
    assert run.returncode == 130, err
    assert err.strip().splitlines()[-1] == (f"qauv sweep: interrupted: {done} of {N} cases done; "
                                            "run the same command to resume"), err
    assert "Traceback" not in err, err
    run = sweep(faults_dir / "faults.toml", out, "--workers", "1")
    assert run.wait(timeout=TIMEOUT) == 0, run.stderr.read()
    assert_accounted_and_equal(out, reference)


@pytest.mark.slow
def test_a_scheduler_without_workers_is_one_line_after_wait_workers(faults_dir):
    with processes() as started:
        _, address = start_scheduler(started, faults_dir)
        started_at = time.monotonic()
        run = sweep(faults_dir / "faults.toml", faults_dir / "out", "--scheduler", address, "--wait-workers", "2")
        _, err = run.communicate(timeout=TIMEOUT)
        assert run.returncode == 2, err
        assert err.strip() == (f"qauv sweep: --scheduler {address}: no worker joined within 2 s (--wait-workers); "
                               "start workers with `dask worker ADDRESS`")
        assert time.monotonic() - started_at >= 2.0
        assert rows(faults_dir / "out") == 0


def test_tls_without_its_settings_is_one_line(faults_dir, capsys, monkeypatch):
    from qauv.cli import main

    for key in [k for k in os.environ if k.startswith("DASK_DISTRIBUTED__COMM__TLS")]:
        monkeypatch.delenv(key)
    assert main(["sweep", "faults.toml", "--out", "out", "--scheduler", "tls://127.0.0.1:8786"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "tls:// needs the client's certificates" in err, err


def crash_or_row(case):
    """A task that takes its worker process down for case 1 and returns a row for the others."""
    if case.index == 1:
        os._exit(1)
    return {"case": case.index, "seed": case.seed, "status": "ok"}, None


@pytest.mark.slow
def test_a_case_that_crashes_its_worker_each_time_is_a_row_saying_so_and_the_others_run():
    """Dask gives up at the first death (allowed-failures 0), also on cases queued on the same worker: only
    the case that crashes it is a crash row."""
    import cloudpickle
    import dask.config
    from distributed import Client, LocalCluster

    from qauv.studies.campaigns.campaign import collect
    from qauv.studies.campaigns.sweep_cases import Case

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers do not import the tests
    cases = [Case(k, 100 + k, {}) for k in range(4)]
    rows = {}
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                         dashboard_address=None) as cluster, Client(cluster) as client:
        not_run = collect(client, lambda c, case: c.submit(crash_or_row, case, pure=False), cases,
                          lambda case, row, files: rows.setdefault(case.index, row))
    assert not_run == {} and sorted(rows) == [0, 1, 2, 3], "every case is a row"
    assert [rows[k]["status"] for k in (0, 2, 3)] == ["ok"] * 3
    assert rows[1]["status"].startswith("crashed its worker process each time it ran, also alone (KilledWorker: "), \
        rows[1]["status"]


def test_a_workers_versions_are_compared_with_the_clients_one_by_one():
    import importlib.metadata
    import platform

    from qauv.studies.campaigns.cluster import local_versions, mismatches

    mine = local_versions()
    assert mine == {"qauv-fmi": importlib.metadata.version("qauv-fmi"),
                    "distributed": importlib.metadata.version("distributed"), "CPython": platform.python_version()}
    assert mismatches(mine, dict(mine)) == ""
    theirs = {**mine, "qauv-fmi": None, "distributed": "1.0"}
    assert mismatches(mine, theirs) == (f"qauv-fmi is not installed (client: {mine['qauv-fmi']}); "
                                        f"distributed 1.0 (client: {mine['distributed']})")


#: Another CPython with this one's distributed and without qauv-fmi (.ci/run makes it where the machine has a second
#: CPython): for the version check of a real worker.
OTHER_PYTHON = os.environ.get("QAUV_TEST_OTHER_PYTHON")


@pytest.mark.skipif(not OTHER_PYTHON, reason="no second CPython: .ci/run sets QAUV_TEST_OTHER_PYTHON where the "
                                             "machine has one (the check is unit-tested above)")
def test_a_worker_of_another_cpython_is_refused_before_anything_runs(faults_dir):
    """A real `dask worker` of another CPython version (distributed as the client's, qauv-fmi not installed): the
    sweep is refused in one line naming the worker and what differs, exit code 2, nothing run."""
    other = subprocess.run([OTHER_PYTHON, "-c", "import platform, distributed; "
                            "print(platform.python_version(), distributed.__version__)"],
                           capture_output=True, text=True, check=True).stdout.split()
    import platform

    import distributed

    assert other[1] == distributed.__version__ and other[0] != platform.python_version()
    with processes() as started:
        _, address = start_scheduler(started, faults_dir)
        start_worker(started, address, python=OTHER_PYTHON)
        wait_for(lambda: workers_of(address) == 1, "the other CPython's worker")
        run = sweep(faults_dir / "faults.toml", faults_dir / "out", "--scheduler", address)
        out, err = run.communicate(timeout=TIMEOUT)
    assert run.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"qauv sweep: --scheduler {address}: worker tcp://127.0.0.1:"), err
    assert f"CPython {other[0]} (client: {platform.python_version()})" in lines[0], err
    assert "qauv-fmi is not installed" in lines[0] and lines[0].endswith("nothing was run"), err
    assert rows(faults_dir / "out") == 0


@pytest.mark.parametrize("seconds", ["0", "-5", "nan"])
def test_wait_workers_must_be_a_positive_time(faults_dir, capsys, seconds):
    from qauv.cli import main

    assert main(["sweep", "faults.toml", "--out", "out", "--wait-workers", seconds]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"qauv sweep: --wait-workers {float(seconds):g}: expected a number of seconds > 0", err
    assert not (faults_dir / "out").exists()


def test_a_worker_that_cannot_write_the_fmu_files_runs_no_case_names_the_file_and_a_resume_runs_them(faults_dir):
    """Files of 40 kB at most (RLIMIT_FSIZE, for the sweep and its LocalCluster's worker alike; CPython ignores
    SIGXFSZ, so the write is EFBIG): the worker cannot write the FMU files into its temporary folder. Its cases are
    not run (exit code 3), the reason names the file, no traceback; the same command without the limit runs them."""
    import resource

    def limited():
        resource.setrlimit(resource.RLIMIT_FSIZE, (40 << 10, resource.getrlimit(resource.RLIMIT_FSIZE)[1]))

    command = [sys.executable, "-m", "qauv.cli", "sweep", "faults.toml", "--out", "out", "--workers", "1"]
    run = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT, preexec_fn=limited)
    assert run.returncode == 3, run.stderr
    assert "Traceback" not in run.stderr, run.stderr
    assert re.fullmatch(rf"qauv sweep: {N} cases: 0 ok, 0 failed, {N} not run → out/cases\.csv \(first reason: worker "
                        r"tcp://127\.0\.0\.1:\d+: /\S+/qauv-fmus-\w+/QAUV\w+\.fmu: File too large: the worker cannot "
                        r"write the campaign's FMU files in its temporary folder \(TMPDIR\): free some space there\); "
                        r"run the same command to run them", run.stderr.strip().splitlines()[-1]), run.stderr
    assert rows(faults_dir / "out") == 0
    again = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT)
    assert again.returncode == 0, again.stderr
    table = pd.read_csv(faults_dir / "out" / "cases.csv")
    assert sorted(table["case"]) == list(range(N)) and (table["status"] == "ok").all()
