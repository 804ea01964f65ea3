"""The Dask cluster a campaign runs on: connected, with workers, and the workers checked before any case.

Without a scheduler address the cluster is local: worker processes with one
thread each, on the loopback interface, dashboard on loopback too. With one,
the client connects to it (tcp://, or tls:// with the certificates of Dask's
configuration), waits up to `wait_workers` seconds for a worker, and checks
that every worker runs this package, distributed and CPython at the client's
versions (docs/campaigns.md, "Fault model"). Every refusal is one
ConfigurationError line. This module loads distributed: its importers import it only to run a campaign.
"""
from __future__ import annotations

import logging
import os
import signal
import threading
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import TYPE_CHECKING, cast

import dask.config
from distributed import Client, LocalCluster
from distributed.versions import VersionMismatchWarning, get_versions

from qauv.errors import ConfigurationError
from qauv.studies.campaigns import WAIT_WORKERS
from qauv.studies.campaigns.case_process import one_line

if TYPE_CHECKING:
    from distributed.client import VersionsDict

#: What a worker must have at the client's version (the names distributed.versions reports them by).
VERSIONS = {"qauv-fmi": "qauv-fmi", "distributed": "distributed", "CPython": "python"}
_TLS_KEYS = ("distributed.comm.tls.ca-file", "distributed.comm.tls.client.cert")


@contextmanager
def campaign_client(scheduler: str | None = None, workers: int | None = None,
                    wait_workers: float = WAIT_WORKERS) -> Iterator[Client]:
    """A distributed.Client on the cluster at `scheduler` (default: a LocalCluster of `workers` processes).

    Parameters
    ----------
    scheduler : str, optional
        tcp://host:port or tls://host:port of a running scheduler.
    workers : int, optional
        Worker processes of the local cluster (default: the cores).
    wait_workers : float
        Seconds to wait for a first worker (s).

    Raises
    ------
    qauv.errors.ConfigurationError
        No connection, TLS without its settings, no worker within `wait_workers`,
        or a worker whose versions differ from the client's.
    """
    if not scheduler:
        with cluster_address(None, workers) as address, Client(address) as client:
            _check_workers(client, "the local cluster", wait_workers)
            yield client
        return
    _check_cluster_options(scheduler, workers)
    _check_tls(scheduler)
    try:
        with warnings.catch_warnings():  # distributed's table of versions: _check_workers says what differs, in a line
            warnings.simplefilter("ignore", VersionMismatchWarning)
            client = Client(scheduler)
    except (OSError, ValueError, TypeError) as error:
        raise ConfigurationError(f"--scheduler {scheduler}: cannot connect: {one_line(error)}") from None
    log = logging.getLogger("distributed.client")
    level = log.level
    log.setLevel(logging.CRITICAL)  # a lost scheduler is the campaign's closing line, not a logged traceback
    try:
        with client:
            _check_workers(client, f"--scheduler {scheduler}", wait_workers)
            yield client
    finally:
        log.setLevel(level)


@contextmanager
def cluster_address(scheduler: str | None = None, workers: int | None = None) -> Iterator[str]:
    """The scheduler address of one or more campaigns: `scheduler`, or that of a LocalCluster for the block.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler, yielded as it is.
    workers : int, optional
        Worker processes of the local cluster (default: the cores): one thread each, on loopback,
        started with SIGINT ignored (Ctrl-C is the client's to handle).

    Raises
    ------
    qauv.errors.ConfigurationError
        Both `scheduler` and `workers` given.
    """
    _check_cluster_options(scheduler, workers)
    if scheduler:
        yield scheduler
        return
    with _sigint_ignored():  # the worker processes inherit it: SIGINT (Ctrl-C) is this process's to handle
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address="127.0.0.1:0")
    with cluster:
        yield cluster.scheduler_address


def local_versions() -> dict[str, str | None]:
    """{name: version or None (not installed)} of VERSIONS in this process."""
    return _named(get_versions(packages=[VERSIONS["qauv-fmi"]])["packages"])


def _named(packages: Mapping[str, str | None]) -> dict[str, str | None]:
    """VERSIONS' versions from distributed.versions' {package: version}; CPython as major.minor.micro."""
    found = {name: packages.get(key) for name, key in VERSIONS.items()}
    python = found["CPython"]
    found["CPython"] = ".".join(python.split(".")[:3]) if python else None
    return found


def mismatches(expected: Mapping[str, str | None], found: Mapping[str, str | None]) -> str:
    """The differences of a worker's versions from the client's, as one line ("" when none).

    Parameters
    ----------
    expected : dict
        {name: version} of the client (local_versions()).
    found : dict
        {name: version, or None where it is not installed} of the worker.

    Returns
    -------
    str
        "; "-separated differences, e.g. "CPython 3.12.1 (client: 3.11.9)".
    """
    differences = []
    for name, version in expected.items():
        theirs = found.get(name)
        if theirs is None:
            differences.append(f"{name} is not installed (client: {version})")
        elif theirs != version:
            differences.append(f"{name} {theirs} (client: {version})")
    return "; ".join(differences)


def _check_cluster_options(scheduler: str | None, workers: int | None) -> None:
    if scheduler and workers:
        raise ConfigurationError(f"--workers {workers} is for the local cluster; the cluster at {scheduler} "
                                 "has its own workers")


def _check_workers(client: Client, where: str, wait_workers: float) -> None:
    """Wait for a first worker, then refuse the cluster if any worker's versions differ from the client's."""
    try:
        client.wait_for_workers(1, timeout=wait_workers)
    except TimeoutError:
        raise ConfigurationError(f"{where}: no worker joined within {wait_workers:g} s (--wait-workers); "
                                 "start workers with `dask worker ADDRESS`") from None
    expected = local_versions()
    versions = cast("VersionsDict", client.get_versions(check=False, packages=[VERSIONS["qauv-fmi"]]))  # not async
    found = versions["workers"]
    silent = sorted(set(client.scheduler_info()["workers"]) - set(found))
    if silent:
        raise ConfigurationError(f"{where}: worker {silent[0]} did not report its versions; nothing was run")
    for worker in sorted(found):
        differences = mismatches(expected, _named(found[worker]["packages"]))
        if differences:
            raise ConfigurationError(f"{where}: worker {worker}: {differences}; nothing was run")


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored in the main thread while in the block (elsewhere, nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _check_tls(scheduler: str) -> None:
    if scheduler.startswith("tls://") and not all(dask.config.get(key, None) for key in _TLS_KEYS):
        raise ConfigurationError(f"--scheduler {scheduler}: tls:// needs the client's certificates in Dask's "
                                 "configuration (distributed.comm.tls.ca-file, distributed.comm.tls.client.cert "
                                 "and .key, e.g. DASK_DISTRIBUTED__COMM__TLS__CA_FILE)")
