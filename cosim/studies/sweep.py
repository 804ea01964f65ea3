"""Run a sweep's cases on Dask workers and collect them into DIR/cases.csv.

The client checks the spec, sends the FMU files to the workers as bytes (a
worker plugin writes them once into the worker's own temporary folder: no
shared file system is needed; each FMU is extracted there at its first case
and reused by the worker's later cases, also those of later sweeps of the same
files on the same cluster) and submits one task per case not yet in
cases.csv. Each task runs its case in the worker's process
(cosim.studies.case_run) and returns the metrics, which the client appends to
cases.csv as they arrive. A case that fails, or whose worker dies, is a row
with its error. Without a scheduler address the cluster is local: worker
processes with one thread each (the FMUs hold the GIL), on the loopback interface.
"""
import hashlib
import os
import shutil
import tempfile
import time
import zlib
from contextlib import contextmanager
from pathlib import Path

from distributed import WorkerPlugin

from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.results import RUN_INFO
from qauv.cosim.studies.case_run import one_line, run_case
from qauv.cosim.studies.cases_table import CasesTable, columns
from qauv.cosim.studies.metrics import COLUMNS
from qauv.cosim.studies.sweep_cases import sweep_cases
from qauv.cosim.studies.sweep_spec import (ConfigurationError, apply_parameters, base_system, check_spec,
                                           spec_toml)

SPEC_FILE, CASES_FILE, CASES_DIR = "sweep.toml", "cases.csv", "cases"
#: What a kept case leaves in DIR/cases/<case>/: its result and the result's units and provenance.
KEPT_FILES = ("result.csv", RUN_INFO)


class FMUFiles(WorkerPlugin):
    """The FMU files {file name: bytes}, written once into a temporary folder of each worker.

    `extracted` (ExtractedFMUs) extracts each of them once for all the cases the
    worker runs; teardown (the worker's end) deletes the files and the folders.
    Named by the files' names and content, and registered once per cluster: a
    later sweep of the same files finds them written and extracted.
    """

    idempotent = True

    def __init__(self, files):
        self.files = files
        digest = hashlib.sha256()
        for name in sorted(files):
            digest.update(hashlib.sha256(name.encode()).digest() + hashlib.sha256(files[name]).digest())
        self.name = "qauv-fmus-" + digest.hexdigest()[:16]
        self.directory = self.extracted = None

    def setup(self, worker):
        self.directory = tempfile.mkdtemp(prefix="qauv-fmus-")
        for name, data in self.files.items():
            Path(self.directory, name).write_bytes(data)
        self.extracted = ExtractedFMUs()

    def teardown(self, worker):
        shutil.rmtree(self.directory, ignore_errors=True)
        self.extracted.close()


def run_sweep(spec, out, scheduler=None, workers=None, progress=None, figures=True):
    """Run the cases of `spec` not yet in out/cases.csv; write sweep.toml, cases.csv and the figures.

    Parameters
    ----------
    spec : SweepSpec
        As load_spec gives it; checked here against the FMUs before anything runs.
    out : path
        The output folder; a folder of the same sweep is resumed.
    scheduler : str, optional
        Address of a running Dask scheduler (tcp:// or tls://, security from
        Dask's configuration); default a LocalCluster of `workers` processes.
    workers : int, optional
        Worker processes of the local cluster (default: the cores).
    progress : callable, optional
        progress(fraction, detail) after each case.
    figures : bool
        Draw the figures (a league draws its own instead).

    Returns
    -------
    list of Path
        The files written: cases.csv, then the figures.
    """
    from qauv.cosim.studies.sweep_figures import sweep_figures

    if scheduler and workers:
        raise ConfigurationError(f"--workers {workers} is for the local cluster; the cluster at {scheduler} "
                                 "has its own workers")
    nominal = check_spec(spec)
    cases = sweep_cases(spec, nominal)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _record_spec(out / SPEC_FILE, spec)
    table = CasesTable(out / CASES_FILE, columns(spec))
    try:
        todo = [case for case in cases if case.index not in table.done]
        if todo:
            _run_cases(spec, todo, table, out, scheduler, workers, progress, len(cases))
    finally:
        table.close()
    return [out / CASES_FILE] + (sweep_figures(out / CASES_FILE, spec, out) if figures else [])


def run_case_task(spec, case, plugin, keep):
    """On a worker: run `case` of `spec`; its cases.csv fields and kept files ({name: zlib bytes} or None)."""
    from distributed import get_worker

    worker = get_worker()
    fmus = worker.plugins[plugin]
    system = base_system(spec, fmus.directory)
    apply_parameters(system, case.values)
    started = time.perf_counter()
    if keep == "none":  # nothing to keep: the metrics' columns only, in memory (no files, no writer process)
        system.record = list(COLUMNS)
        outcome, kept = run_case(system, None, spec.t_steady, fmus.extracted), None
    else:
        with tempfile.TemporaryDirectory(prefix="qauv-case-") as tmp:
            outcome = run_case(system, tmp, spec.t_steady, fmus.extracted)
            files = [Path(tmp, name) for name in KEPT_FILES]
            wanted = keep == "all" or outcome["status"] != "ok"
            kept = {f.name: zlib.compress(f.read_bytes()) for f in files if f.exists()} if wanted and \
                files[0].exists() else None
    return {"case": case.index, "seed": case.seed, **case.values, **outcome,
            "wall_time": round(time.perf_counter() - started, 3), "worker": worker.address}, kept


def _run_cases(spec, todo, table, out, scheduler, workers, progress, total):
    from distributed import as_completed

    files = {Path(c.fmu).name: Path(c.fmu).read_bytes() for c in base_system(spec).components}
    plugin = FMUFiles(files)
    failed, started = 0, time.perf_counter()
    with _client(scheduler, workers) as client:
        client.register_plugin(plugin)
        futures = {client.submit(run_case_task, spec, case, plugin.name, spec.keep, pure=False): case for case in todo}
        for n, future in enumerate(as_completed(futures), 1):
            case = futures.pop(future)
            try:
                row, kept = future.result()
            except Exception as error:  # e.g. KilledWorker: the case took its worker down each time it ran
                row, kept = {"case": case.index, "seed": case.seed, **case.values, "status": one_line(error)}, None
            table.append(row)
            if kept is not None:
                folder = out / CASES_DIR / str(case.index)
                folder.mkdir(parents=True, exist_ok=True)
                for name, data in kept.items():
                    (folder / name).write_bytes(zlib.decompress(data))
            failed += row["status"] != "ok"
            if progress:
                rate = 60 * n / (time.perf_counter() - started)
                progress(len(table.done) / total, f"{len(table.done)}/{total} cases, {failed} failed, "
                                                  f"{rate:.1f} cases/min")


@contextmanager
def _client(scheduler, workers):
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler)
        except (OSError, ValueError) as error:
            raise ConfigurationError(f"--scheduler {scheduler}: cannot connect: {one_line(error)}") from None
        with client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as client:
        yield client


def _record_spec(path, spec):
    """Write sweep.toml, or check that the one there is this spec (a resumed sweep)."""
    text = spec_toml(spec)
    if path.exists() and path.read_text() != text:
        raise ConfigurationError(f"{path.parent} holds another sweep ({path} differs from this spec): "
                                 "use another output folder")
    path.write_text(text)
