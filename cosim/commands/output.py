"""The output folder of a command: checked before anything runs (and before anything is made), and held by one
command at a time (folder_lock)."""
from __future__ import annotations

import getpass
import json
import os
import shutil
import socket
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from filelock import FileLock, Timeout

from qauv.errors import ConfigurationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Iterator
    from typing import TextIO

    from qauv.cosim.engine.plan import Plan


def check_out_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check that the folder `path` exists or can be made, and can be written; nothing is created.

    Parameters
    ----------
    path : path-like
        The output folder a command writes into.
    option : str
        The option that named it, for the message.

    Returns
    -------
    pathlib.Path
        `path`.

    Raises
    ------
    qauv.errors.ConfigurationError
        `path` or one of its parents is a file, or the nearest existing folder cannot be written.
    """
    path = Path(path)
    existing = next(p for p in (path, *path.parents) if p.exists())
    if not existing.is_dir():
        raise ConfigurationError(f"{option} {path}: {existing} is a file, expected a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigurationError(f"{option} {path}: {existing} cannot be written, expected a writable folder")
    return path


#: The pid a holder file records: None for this process's own; the child process of a contained command sets the
#: command's, the pid its user sees (qauv.cosim.commands.contained).
COMMAND_PID: int | None = None


@contextmanager
def folder_lock(folder: str | os.PathLike[str], what: str) -> Iterator[None]:
    """Hold `folder` for one `what` (a run, a campaign); a second is refused with one line naming the holder.

    Parameters
    ----------
    folder : Path
        The output folder (it exists); the lock is folder/.<what>.lock (a filelock.FileLock, released when
        the process ends however it ends), the holder (pid, user, host, since when) folder/.<what>.holder.
    what : str
        What holds it, in the file names and the message: "run", "campaign".

    Raises
    ------
    qauv.errors.ConfigurationError
        Another process holds the folder.
    """
    folder = Path(folder)
    lock = FileLock(folder / f".{what}.lock")
    try:
        lock.acquire(timeout=0)
    except Timeout:
        raise ConfigurationError(f"{folder} is in use by another {what} ({_holder(folder, what)}): wait for it to "
                                 "end or use another output folder") from None
    try:
        replace_atomically(folder / f".{what}.holder", json.dumps(
            {"pid": COMMAND_PID or os.getpid(), "host": socket.gethostname(), "user": _user(),
             "since": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())}))
        yield
    finally:
        lock.release()


def replace_atomically(path: Path, text: str) -> None:
    """Write `text` to `path` through a synced temporary file in its folder and a rename.

    Parameters
    ----------
    path : Path
        The file; it keeps its permissions when it exists.
    text : str
    """
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.fchmod(handle, path.stat().st_mode if path.exists() else 0o666 & ~_umask())
        with os.fdopen(handle, "w", newline="") as file:
            file.write(text)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _user() -> str:
    try:
        return getpass.getuser()
    except (OSError, KeyError):  # no user name for this uid (e.g. in a container)
        return f"uid {os.getuid()}"


def _holder(folder: Path, what: str) -> str:
    """Who holds `folder` for a `what` (folder_lock), from its holder file; "holder not yet recorded" while there
    is none, or where it is not a holder's (not JSON, not every field)."""
    try:
        holder = json.loads((folder / f".{what}.holder").read_text())
    except (OSError, ValueError):
        holder = None
    if not isinstance(holder, dict) or any(field not in holder for field in ("pid", "user", "host", "since")):
        return "holder not yet recorded"
    return f"pid {holder['pid']} of {holder['user']} on {holder['host']}, since {holder['since']}"


#: Bytes a result.csv cell takes on average, its comma included: 600 s of the paper's closed loop at 0.01 s
#: (60,001 rows × 48 columns) make 49.3 MB, 17.1 bytes a cell (Reals in their shortest round-trip form).
BYTES_PER_CELL = 20


def result_size(plan: Plan, every: int = 1) -> tuple[int, int, int]:
    """(rows, columns, bytes) of the result.csv a Plan writes: its estimate from BYTES_PER_CELL.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
    every : int
        A row every `every` steps (qauv.cosim.engine.plan.output_every), and the last.

    Returns
    -------
    tuple of int
    """
    rows, columns = plan.n_steps // every + 1 + (plan.n_steps % every > 0), 1 + len(plan.record)
    return rows, columns, rows * columns * BYTES_PER_CELL


def warn_if_too_large(plan: Plan, folder: str | os.PathLike[str], every: int = 1, out: TextIO | None = None) -> bool:
    """One warning line on stderr (or `out`) when the result.csv of `plan` would not fit the free space of `folder`.

    Parameters
    ----------
    plan : qauv.cosim.engine.plan.Plan
    folder : path
        The output folder (it exists).
    every : int
        A row every `every` steps, and the last.
    out : file, optional
        Where the line goes (default sys.stderr).

    Returns
    -------
    bool
        True when it warned.
    """
    rows, columns, size = result_size(plan, every)
    free = shutil.disk_usage(folder).free
    if size <= free:
        return False
    print(f"qauv run: warning: result.csv would take about {size / 1e9:.3g} GB ({rows:,} rows × {columns} columns × "
          f"~{BYTES_PER_CELL} bytes), more than the {free / 1e9:.3g} GB free in {folder}: the run stops where the disk "
          "is full (exit code 4); record fewer rows (--output-interval), a shorter --stop-time or a longer --step",
          file=out or sys.stderr)
    return True
