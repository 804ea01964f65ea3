"""A campaign's cases on a Dask cluster, each accounted for: done (a row of cases.csv) or not run.

A case is done when its task returns: ok, or failed by the model (a row with
the FMU's message). Any other ending is the infrastructure's: the task was
cancelled, the scheduler or its worker was lost, the worker could not run it.
Such a case is not run: it gets no row and runs again when the same command
is run again. Dask gives up on a case whose workers died while running it
(KilledWorker, after distributed.scheduler.allowed-failures deaths), also on
an innocent case that shared a worker with the one that crashed it; so such a
case, and a case whose own case process died (CaseCrashed,
qauv.studies.campaigns.case_process), runs again once the others are done, alone on
the cluster, and only a second crash then makes it a row saying that it
crashed (docs/campaigns.md, "Fault model"). One campaign at a time writes into a
folder (campaign_lock). This module loads distributed: its importers import it only to run a campaign.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

from distributed import KilledWorker, wait
from distributed.client import FuturesCancelledError
from distributed.client import TimeoutError as DaskTimeout  # pyright: ignore[reportPrivateImportUsage] (not in its __all__)
from distributed.comm import CommClosedError  # pyright: ignore[reportPrivateImportUsage] (not in its __all__)

from qauv.cosim.commands.output import folder_lock
from qauv.errors import ConfigurationError
from qauv.studies.campaigns.case_process import CaseCrashed, one_line
from qauv.studies.campaigns.cases_table import replace_atomically

if TYPE_CHECKING:
    from distributed import Client, Future

    from qauv.studies.campaigns.sweep_cases import Case

#: Seconds between two looks at the futures (progress lines, SIGINT).
POLL = 1.0


@contextmanager
def campaign_lock(folder: Path) -> Iterator[None]:
    """Hold `folder` for one campaign; a second is refused with one line naming the holder.

    Parameters
    ----------
    folder : Path
        The campaign's output folder (it exists); the lock is folder/.campaign.lock, the holder
        (pid, user, host, since when) in folder/.campaign.holder (qauv.cosim.commands.output.folder_lock).

    Raises
    ------
    qauv.errors.ConfigurationError
        Another process holds the folder.
    """
    with folder_lock(folder, "campaign"):
        yield


def record_campaign(path: Path, text: str, kind: str) -> None:
    """Write a campaign's record (sweep.toml, league.toml), or check that the one there is this campaign's.

    A folder is resumed only by the campaign that started it; since builds are reproducible, an unchanged FMU
    keeps its SHA-256 from one build to the next.

    Parameters
    ----------
    path : pathlib.Path
        The record's file.
    text : str
        This campaign's record.
    kind : str
        "sweep" or "league", for the message.

    Raises
    ------
    ConfigurationError
        The folder holds another campaign: the message names the first line that differs.
    """
    if path.exists():
        old = path.read_text()
        if old != text:
            raise ConfigurationError(f"{path.parent} holds another {kind} ({path} differs: "
                                     f"{_first_difference(old, text)}): use another output folder")
    replace_atomically(path, text)


def _first_difference(old: str, new: str) -> str:
    """'line N is X there, Y here' for the first line where two texts differ."""
    old_lines, new_lines = old.splitlines(), new.splitlines()
    n = next((i for i, (a, b) in enumerate(zip(old_lines, new_lines)) if a != b), min(len(old_lines), len(new_lines)))
    there = old_lines[n] if n < len(old_lines) else "(the end)"
    here = new_lines[n] if n < len(new_lines) else "(the end)"
    return f"line {n + 1} is {there!r} there, {here!r} here"


def collect(client: Client, submit: Callable[[Client, Case], Future], cases: Sequence[Case],
            record: Callable[[Case, dict[str, object], dict[str, bytes] | None], object],
            progress: Callable[[], object] | None = None) -> dict[int, str]:
    """Run `cases` on `client` and hand each done case's result to `record`; the cases not run {index: reason}.

    Parameters
    ----------
    client : distributed.Client
    submit : callable
        submit(client, case) -> the case's future, whose result is (row, files), or (CaseCrashed, None) when the
        case's process died.
    cases : list of Case
        The cases to run.
    record : callable
        record(case, row, files) for each done case; a case without a row is not run.
    progress : callable, optional
        progress() about every POLL seconds and after each case.

    Returns
    -------
    dict
        {case index: one-line reason} of the cases not run.
    """
    futures = {submit(client, case): case for case in cases}
    suspects, not_run = [], {}  # suspects: the cases of a first crash, each run again alone at the end
    alone = set()  # the indices of the cases run again alone
    try:
        while futures or suspects:
            if not futures:
                case = suspects.pop(0)
                futures[submit(client, case)] = case
                alone.add(case.index)
            try:
                wait(list(futures), timeout=POLL, return_when="FIRST_COMPLETED")
            except (TimeoutError, DaskTimeout, FuturesCancelledError):  # nothing yet, or cancelled: see below
                pass
            for future in [f for f in futures if f.done()]:
                case = futures.pop(future)
                try:
                    row, files = future.result()
                    if isinstance(row, Exception):  # a CaseCrashed, or why the worker could not run it
                        raise row
                except (KilledWorker, CaseCrashed) as error:
                    if case.index not in alone:
                        suspects.append(case)  # it may have shared a worker with the case that crashed it
                        continue
                    row, files = _crash_row(case, error), None
                except Exception as error:  # the infrastructure's: not a row, run again on resume
                    not_run[case.index] = _reason(error)
                    continue
                record(case, row, files)
            if progress:
                progress()
    except KeyboardInterrupt:
        client.cancel(list(futures))
        raise
    return not_run


def _crash_row(case: Case, error: Exception) -> dict[str, object]:
    """The row of a case that took its worker's case process (CaseCrashed) or the worker itself (KilledWorker)
    down each time it ran, the last time alone."""
    process = "case process" if isinstance(error, CaseCrashed) else "worker process"
    return {"case": case.index, "seed": case.seed, **case.values,
            "status": f"crashed its {process} each time it ran, also alone ({one_line(error)})"}


def _reason(error: Exception) -> str:
    """Why a case was not run, in one line: a cancellation's reason (e.g. scheduler-connection-lost), else the error."""
    reason = getattr(error, "reason", None)
    if isinstance(reason, str):
        return f"cancelled, {reason}"
    return f"connection lost ({type(error).__name__})" if isinstance(error, CommClosedError) else one_line(error)
