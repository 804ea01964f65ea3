"""A campaign's cases on a Dask cluster, each accounted for: done (a row of cases.csv) or not run.

A case is done when its task returns: ok, or failed by the model (a row with
the FMU's message). Any other ending is the infrastructure's: the task was
cancelled, the scheduler or its worker was lost, the worker could not run it.
Such a case is not run: it gets no row and runs again when the same command
is run again. Dask gives up on a case whose workers died while running it
(KilledWorker, after distributed.scheduler.allowed-failures deaths), also on
an innocent case that shared a worker with the one that crashed it; so such a
case, and a case whose own case process died (CaseCrashed,
qauv.studies.case_process), runs again once the others are done, alone on
the cluster, and only a second crash then makes it a row saying that it
crashed (docs/campaigns.md, "Fault model"). One campaign at a time writes into a
folder (campaign_lock).
"""
from contextlib import contextmanager

from qauv.cosim.commands.output import folder_lock
from qauv.studies.case_run import one_line
from qauv.errors import QAUVError

#: Seconds between two looks at the futures (progress lines, SIGINT).
POLL = 1.0


class CasesNotRun(QAUVError):
    """Some cases were not run (infrastructure); the message is the closing line, `tally` the Tally. Exit code 3."""

    exit_code = 3

    def __init__(self, message, tally=None):
        super().__init__(message)
        self.tally = tally


class Interrupted(QAUVError):
    """SIGINT: the rows so far are on disk; the same command resumes. Exit code 130."""

    exit_code = 130


@contextmanager
def campaign_lock(folder):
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


def collect(client, submit, cases, record, progress=None):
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
    from distributed import KilledWorker, wait
    from distributed.client import FuturesCancelledError
    from distributed.client import TimeoutError as DaskTimeout

    from qauv.studies.case_process import CaseCrashed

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
                    if isinstance(row, CaseCrashed):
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


def _crash_row(case, error):
    """The row of a case that took its worker's case process (CaseCrashed) or the worker itself (KilledWorker)
    down each time it ran, the last time alone."""
    from qauv.studies.case_process import CaseCrashed

    process = "case process" if isinstance(error, CaseCrashed) else "worker process"
    return {"case": case.index, "seed": case.seed, **case.values,
            "status": f"crashed its {process} each time it ran, also alone ({one_line(error)})"}


def _reason(error):
    """Why a case was not run, in one line: a cancellation's reason (e.g. scheduler-connection-lost), else the error."""
    from distributed.comm import CommClosedError

    reason = getattr(error, "reason", None)
    if isinstance(reason, str):
        return f"cancelled, {reason}"
    return f"connection lost ({type(error).__name__})" if isinstance(error, CommClosedError) else one_line(error)
