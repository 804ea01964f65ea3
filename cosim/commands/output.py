"""The output folder of a command, checked before anything runs (and before anything is made)."""
import os
from pathlib import Path

from qauv.errors import ConfigurationError


def check_out_dir(path, option="--out"):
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
