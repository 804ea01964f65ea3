"""The output folder of a command, checked before anything runs."""
import tempfile
from pathlib import Path

from qauv.errors import ConfigurationError


def check_out_dir(path, option="--out"):
    """Make the folder `path` (and its parents) and check that a file can be written in it.

    Parameters
    ----------
    path : path-like
        The output folder a command writes into.
    option : str
        The option that named it, for the message.

    Returns
    -------
    pathlib.Path
        `path`, an existing, writable folder.

    Raises
    ------
    qauv.errors.ConfigurationError
        `path` or one of its parents is a file, or the folder cannot be made or written.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except (FileExistsError, NotADirectoryError):
        blocking = next(p for p in (path, *path.parents) if p.exists())
        raise ConfigurationError(f"{option} {path}: {blocking} is a file, expected a folder") from None
    except OSError as error:
        raise ConfigurationError(f"{option} {path}: cannot write there ({error.strerror or error}), "
                                 "expected a writable folder") from None
    return path
