"""Run a sweep's cases on Dask workers and collect them into DIR/cases.csv.

The client checks the spec, takes DIR for this campaign alone
(qauv.studies.campaigns.campaign.campaign_lock), connects to the cluster and checks its
workers (qauv.studies.campaigns.cluster), sends the FMU files to the workers as bytes
(a worker plugin writes them once into the worker's own temporary folder: no
shared file system is needed; each FMU is extracted there at its first case
and reused by the worker's later cases, also those of later sweeps of the same
files on the same cluster) and submits one task per case not yet in
cases.csv. Each task runs its case in the worker's case process
(qauv.studies.campaigns.case_process: a process of its own beside the worker, within a
wall-time limit, replaced after a case that did not end ok) and returns the
metrics, which the client appends to cases.csv as they arrive. A case that fails in the model is a row with its
error; a case the infrastructure did not run (a lost scheduler or worker) is
no row and runs when the same command is run again (docs/campaigns.md).
DIR/run.json has the facts of the sweep's last start (cosim.engine.provenance).
This module loads distributed (the Dask workers and the case processes import it too): its importers import it
only to run a campaign.
"""
from __future__ import annotations

import hashlib
import shutil
import tempfile
import threading
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from distributed import WorkerPlugin, get_worker

from qauv.cosim.engine.extracted import ExtractedFMUs
from qauv.cosim.engine.instance_pool import InstancePool
from qauv.cosim.engine.memory import memory_note
from qauv.cosim.engine.provenance import provenance
from qauv.cosim.engine.results import RUN_INFO, write_run_info
from qauv.errors import CasesNotRun, Interrupted
from qauv.studies.campaigns import WAIT_WORKERS
from qauv.studies.campaigns.campaign import campaign_lock, collect, record_campaign
from qauv.studies.campaigns.case_process import CaseCrashed, CaseProcess, CaseTimeout
from qauv.studies.campaigns.case_run import run_case
from qauv.studies.campaigns.cases_table import CASES_FILE, CasesTable, Tally, columns
from qauv.studies.campaigns.cluster import campaign_client, local_versions, mismatches
from qauv.studies.campaigns.sweep_cases import sweep_cases
from qauv.studies.campaigns.sweep_spec import apply_parameters, base_system, check_spec, spec_fmus, spec_toml
from qauv.studies.metrics import COLUMNS

if TYPE_CHECKING:
    from distributed import Client, Future, Worker

    from qauv.studies.campaigns.sweep_cases import Case
    from qauv.studies.campaigns.sweep_spec import SweepSpec

SPEC_FILE, CASES_DIR = "sweep.toml", "cases"
#: Where a worker's FMUs are extracted, in its folder of FMU files.
EXTRACTED_DIR = "extracted"
#: What a kept case leaves in DIR/cases/<case>/: its result and the result's units and provenance.
KEPT_FILES = ("result.csv", RUN_INFO, "run.mcap")  # run.mcap: with the spec's mcap = true


class FMUFiles(WorkerPlugin):
    """The FMU files {file name: bytes}, written once into a temporary folder of each worker.

    `extracted` (ExtractedFMUs) extracts each of them once for all the cases the
    worker runs, `cases` (CaseProcess) runs each case in a process beside the
    worker, which keeps the FMUs' instances from case to case, reset between
    them (run_case_here); teardown (the worker's end) ends the case process
    and deletes the files and the folders.
    Named by the files' names and content, and registered once per cluster: a
    later sweep of the same files finds them written and extracted. A worker
    that joins with other versions than the client's (cluster.VERSIONS) keeps
    them in `mismatch`, and its cases are not run.
    """

    idempotent = True

    def __init__(self, files: Mapping[str, bytes]) -> None:
        self.files = files
        digest = hashlib.sha256()
        for name in sorted(files):
            digest.update(hashlib.sha256(name.encode()).digest() + hashlib.sha256(files[name]).digest())
        self.name = "qauv-fmus-" + digest.hexdigest()[:16]
        self.directory: str | None = None  # the worker's folder of the files, once setup made it
        self.extracted: ExtractedFMUs | None = None
        self.cases = CaseProcess()  # started by setup, on the worker
        self.versions, self.unusable = local_versions(), ""

    def setup(self, worker: Worker) -> None:
        self.unusable = mismatches(self.versions, local_versions()) or self._write_files()
        if self.unusable:
            return
        assert self.directory is not None  # _write_files made it
        self.extracted = ExtractedFMUs(Path(self.directory) / EXTRACTED_DIR)  # shared by its case processes
        self.cases.start()  # its imports overlap the worker's wait for its first case

    def _write_files(self) -> str:
        """Write the FMU files into a new temporary folder: "" when done, else why not, in one line naming the file
        (a full disk, a size limit), for the worker's cases to be refused with (not a traceback in its log)."""
        where = tempfile.gettempdir()
        try:
            self.directory = tempfile.mkdtemp(prefix="qauv-fmus-")
            for name, data in self.files.items():
                where = Path(self.directory, name)
                where.write_bytes(data)
        except OSError as error:
            return f"{error.filename or where}: {error.strerror or error}: the worker cannot write the campaign's " \
                   "FMU files in its temporary folder (TMPDIR): free some space there"
        return ""

    def teardown(self, worker: Worker) -> None:
        self.cases.close()
        if self.directory is not None:
            shutil.rmtree(self.directory, ignore_errors=True)
        if self.extracted is not None:
            self.extracted.close()


def run_sweep(spec: SweepSpec, out: str | PathLike[str], scheduler: str | None = None, workers: int | None = None,
              progress: Callable[[float, str], object] | None = None, wait_workers: float = WAIT_WORKERS,
              summary: Callable[[Tally], object] | None = None, figures: bool = True,
              case_timeout: float | None = None) -> list[Path]:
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
        progress(fraction, detail) after each case and about every second.
    wait_workers : float
        Seconds to wait for a first worker (s).
    summary : callable, optional
        summary(tally) with the cases_table.Tally, whose str is the closing line
        `N cases: K ok, F failed, 0 not run → DIR/cases.csv`.
    figures : bool
        Draw the figures (a league draws its own instead).
    case_timeout : float, optional
        Wall-time limit of each case (s, `--case-timeout`); default: from the case's pace
        (qauv.studies.campaigns.case_process.case_limit). A case past it is a row with status `timeout: ...`.

    Returns
    -------
    list of Path
        The files written: cases.csv, then the figures.

    Raises
    ------
    qauv.errors.ConfigurationError
        The spec, the folder or the cluster was refused; nothing ran.
    CasesNotRun
        Some cases were not run (the infrastructure's fault); the message is the closing line.
    Interrupted
        SIGINT; the rows so far are on disk.
    """
    nominal = check_spec(spec)
    cases = sweep_cases(spec, nominal)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with campaign_lock(out):
        _record_spec(out / SPEC_FILE, spec)
        write_run_info(out / CASES_FILE, provenance(spec_fmus([spec]), system=f"the sweep of {out / SPEC_FILE}"))
        table = CasesTable(out / CASES_FILE, columns(spec))
        not_run: dict[int, str] = {}
        try:
            todo = [case for case in cases if case.index not in table.done]
            if todo:
                not_run = _run_cases(spec, todo, table, out, scheduler, workers, progress, len(cases), wait_workers,
                                     case_timeout)
        except KeyboardInterrupt:
            raise Interrupted(f"interrupted: {len(table.done)} of {len(cases)} cases done; run the same command "
                              "to resume") from None
        finally:
            table.close()
        tally = table.tally(len(cases))
    if not_run:
        reason = next(iter(not_run.values()))
        raise CasesNotRun(f"{tally} (first reason: {reason}); run the same command to run them", tally)
    if summary:
        summary(tally)
    if not figures:
        return [out / CASES_FILE]
    from qauv.studies.campaigns.sweep_figures import (  # inside: pandas, matplotlib only to draw, not in the workers
        sweep_figures,
    )

    return [out / CASES_FILE] + sweep_figures(out / CASES_FILE, spec, out)


#: The FMUs hold the GIL: a worker's threads run its cases one at a time, each with the whole process.
_ONE_CASE_AT_A_TIME = threading.Lock()


def run_case_task(spec: SweepSpec, case: Case, plugin: str, keep: str,
                  limit: float | None = None) -> tuple[dict[str, Any] | Exception, dict[str, bytes] | None]:
    """On a worker: run `case` of `spec` in the worker's case process within `limit` s (default: from its
    pace, qauv.studies.campaigns.case_process); its cases.csv fields and kept files ({name: zlib bytes} or None).
    A case whose process died gives a CaseCrashed in place of its row, for the client to run it once more alone,
    and a worker that cannot run cases (FMUFiles.unusable) a CasesNotRun (qauv.studies.campaigns.campaign.collect;
    returned, not raised, so that the worker logs no failed task)."""
    worker = get_worker()
    fmus = cast(FMUFiles, worker.plugins[plugin])  # _run_cases registered it under this name
    if fmus.unusable:
        return CasesNotRun(f"worker {worker.address}: {fmus.unusable}"), None
    with _ONE_CASE_AT_A_TIME:
        started = time.perf_counter()
        try:
            outcome, kept = fmus.cases.run(run_case_here, (spec, case, fmus.directory, keep), limit)
        except CaseTimeout as error:
            outcome, kept = {"status": f"timeout: {error}"}, None
        except CaseCrashed as error:
            return error, None
        if outcome["status"] != "ok":
            fmus.cases.replace()  # nothing a failing FMU left behind meets the next case
        wall_time = round(time.perf_counter() - started, 3)
    return {"case": case.index, "seed": case.seed, **case.values, **outcome,
            "wall_time": wall_time, "worker": worker.address}, kept


#: {folder of FMU files: (ExtractedFMUs, InstancePool)} of this case process: the FMUs extracted once, their
#: instances kept from case to case and reset between them (qauv.cosim.engine.instance_pool).
_FMUS: dict[str, tuple[ExtractedFMUs, InstancePool]] = {}


def run_case_here(spec: SweepSpec, case: Case, directory: str, keep: str,
                  progress: Callable[[float], object] | None = None) -> tuple[dict[str, Any], dict[str, bytes] | None]:
    """In a case process: run `case` of `spec` with the FMU files of `directory`; (outcome, kept files or None).

    progress(fraction) after each chunk of steps (the case's pace, for its wall-time limit).
    """
    if directory not in _FMUS:
        _FMUS[directory] = ExtractedFMUs(Path(directory) / EXTRACTED_DIR), InstancePool()
    extracted, instances = _FMUS[directory]
    system = base_system(spec, directory)
    apply_parameters(system, case.values)
    if keep == "none":  # nothing to keep: the metrics' columns only, in memory (no files, no writer process)
        system.record = list(COLUMNS)
        return _memory_named(run_case(system, None, spec.t_steady, extracted, instances, progress=progress)), None
    with tempfile.TemporaryDirectory(prefix="qauv-case-") as tmp:
        outcome = _memory_named(run_case(system, tmp, spec.t_steady, extracted, instances, spec.mcap, progress))
        files = [Path(tmp, name) for name in KEPT_FILES]
        wanted = keep == "all" or outcome["status"] != "ok"
        kept = {f.name: zlib.compress(f.read_bytes()) for f in files if f.exists()} if wanted and \
            files[0].exists() else None
    return outcome, kept


def instance_counts(directory: str, progress: Callable[[float], object] | None = None) -> tuple[int, int]:
    """In a case process: (instances created, instances reused) of the FMU files of `directory` so far."""
    pool = _FMUS[directory][1] if directory in _FMUS else None
    return (0, 0) if pool is None else (pool.created, pool.reused)


def _memory_named(outcome: dict[str, Any]) -> dict[str, Any]:
    """`outcome`, its failure's status ending with qauv.cosim.engine.memory.memory_note when there is one."""
    note = memory_note() if outcome["status"] != "ok" and "MemoryError" not in outcome["status"] else None
    return {**outcome, "status": f"{outcome['status']}; {note}"} if note else outcome


def _run_cases(spec: SweepSpec, todo: Sequence[Case], table: CasesTable, out: Path, scheduler: str | None,
               workers: int | None, progress: Callable[[float, str], object] | None, total: int, wait_workers: float,
               case_timeout: float | None) -> dict[int, str]:
    """Run the cases `todo` and append their rows to `table`; the cases not run {index: reason}."""
    files = {Path(c.fmu).name: Path(c.fmu).read_bytes() for c in base_system(spec).components}
    plugin = FMUFiles(files)
    started, ran = time.perf_counter(), len(table.done)

    def submit(client: Client, case: Case) -> Future:
        return client.submit(run_case_task, spec, case, plugin.name, spec.keep, case_timeout, pure=False)

    def record(case: Case, row: Mapping[str, Any], kept: Mapping[str, bytes] | None) -> None:
        if kept is not None:  # the files first: a row on disk means its files are complete
            folder = out / CASES_DIR / str(case.index)
            folder.mkdir(parents=True, exist_ok=True)
            for name, data in kept.items():
                (folder / name).write_bytes(zlib.decompress(data))
        table.append(row)

    def report() -> None:
        assert progress is not None  # report is passed on only with progress
        done = len(table.done)
        rate = 60 * (done - ran) / (time.perf_counter() - started)
        progress(done / total, f"{done}/{total} cases, {table.failed} failed, {rate:.1f} cases/min")

    with campaign_client(scheduler, workers, wait_workers) as client:
        client.register_plugin(plugin)
        return collect(client, submit, todo, record, report if progress else None)


def _record_spec(path: Path, spec: SweepSpec) -> None:
    """Write sweep.toml, or check that the one there is this spec (a resumed sweep)."""
    record_campaign(path, spec_toml(spec), "sweep")
