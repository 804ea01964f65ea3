"""Writing a figure to its file: a figure that does not fit (a full disk or quota, a file past its size limit) is
one qauv.errors.OutputError naming the file, and no partial file stays."""
from __future__ import annotations

import errno
from pathlib import Path

from qauv.errors import FULL, OutputError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from os import PathLike
    from typing import TypeVar

    from matplotlib.figure import Figure

    PathT = TypeVar("PathT", bound="str | PathLike[str]")


def save_figure(fig: Figure, path: PathT, dpi: float) -> PathT:
    """fig.savefig(path, dpi=dpi); `path` back.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : path
        The figure's file, its extension naming the format.
    dpi : float
        Dots per inch.

    Raises
    ------
    qauv.errors.OutputError
        The file did not fit (the OSError's errno is one of qauv.errors.FULL); the partial file is removed.
    """
    try:
        fig.savefig(path, dpi=dpi)
    except OSError as error:
        # an OSError without an errno (None) gets None: not one of FULL
        if errno.errorcode.get(error.errno) not in FULL:  # pyright: ignore[reportArgumentType]
            raise
        if Path(path).is_file():  # the partial figure (never a device such as /dev/full)
            Path(path).unlink()
        raise OutputError(f"{path}: {error.strerror}: the figure did not fit; free some space or write "
                          "elsewhere (--out)") from None
    return path
