"""Where the package's own FMUs are kept when nobody asks for a folder: a user cache keyed by the sources' hash.

The FMU folder is, in this order: the folder of `--fmu-dir` (`chosen_fmu_dir`), the folder
named by the environment variable QAUV_FMU_DIR, else
`$XDG_CACHE_HOME/qauv-fmi/fmus/<hash>` (`~/.cache` when XDG_CACHE_HOME is
unset), where <hash> is the SHA-256 of every source file of every FMU
(qauv.fmus.packaging.sources). A cache folder holds FMUs of exactly those sources,
so an FMU there is built only when missing; in a folder named by the user an
FMU is rebuilt when older than its sources. `cache_root()/extracted` keeps the
FMUs extracted by content (qauv.cosim.engine.extracted). Deleting
`cache_root()` is always safe: what is needed is built again.
"""
import contextlib
import functools
import hashlib
import os
from collections.abc import Iterator
from pathlib import Path

from .sources import QAUV, SLAVES, sources

#: The environment variable naming the FMU folder (a path; relative to the working directory).
ENV = "QAUV_FMU_DIR"


def cache_root() -> Path:
    """The package's user cache folder, `$XDG_CACHE_HOME/qauv-fmi` (default `~/.cache/qauv-fmi`).

    Returns
    -------
    pathlib.Path
    """
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "qauv-fmi"


def sources_digest() -> str:
    """The SHA-256 (hex, first 16 digits) of the sources of every FMU: names inside the package and contents.

    The files are read again only when one of them has changed (size or modification time), so that a command that
    asks for the FMU folder several times hashes them once.

    Returns
    -------
    str
    """
    stamped = []
    for path in sorted({f for name in SLAVES for f in sources(name)}):
        status = path.stat()
        stamped.append((path, status.st_size, status.st_mtime_ns))
    return _digest(tuple(stamped))


@functools.lru_cache(maxsize=8)
def _digest(stamped: tuple[tuple[Path, int, int], ...]) -> str:
    """sources_digest of the files of `stamped`, ((path, size, mtime_ns), ...)."""
    digest = hashlib.sha256()
    for path, _, _ in stamped:
        digest.update(path.relative_to(QAUV).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def fmu_dir(folder: str | Path | None = None) -> Path:
    """The folder of the package's FMUs: `folder` if given, else $QAUV_FMU_DIR, else the cache of these sources.

    Parameters
    ----------
    folder : str or pathlib.Path, optional
        A folder asked for explicitly.

    Returns
    -------
    pathlib.Path
    """
    if folder is not None:
        return Path(folder)
    if _chosen:
        return _chosen[-1]
    if os.environ.get(ENV):
        return Path(os.environ[ENV])
    return cache_root() / "fmus" / sources_digest()


#: The folders chosen by `chosen_fmu_dir` blocks, innermost last.
_chosen: list[Path] = []


@contextlib.contextmanager
def chosen_fmu_dir(folder: str | os.PathLike[str] | None) -> Iterator[None]:
    """Within the block, `fmu_dir()` is `folder` (resolved; `--fmu-dir`), ahead of $QAUV_FMU_DIR; None: no change.

    A setting of this process only: no environment variable is changed, so the processes it starts (campaign
    workers, case processes) get their FMU files from the arguments of their cases, never from it.
    """
    if folder is None:
        yield
        return
    _chosen.append(Path(folder).resolve())
    try:
        yield
    finally:
        _chosen.pop()


def is_cache(folder: str | Path) -> bool:
    """Whether `folder` is a cache folder of fmu_dir (keyed by the sources' hash), not one a user named.

    Parameters
    ----------
    folder : str or pathlib.Path

    Returns
    -------
    bool
    """
    return Path(folder).resolve().parent == (cache_root() / "fmus").resolve()
