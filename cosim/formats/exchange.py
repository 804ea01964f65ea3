"""What the SSP, OSP and container exports share: FMU file names, XML literals, safe writing.

The exports start from `cosim.plan.make_plan(system)`, so that a system is
checked against its FMUs exactly as the master checks it, and raise
ConfigurationError (exit code 2) with one line naming what is at fault.
"""
import os
import shutil
from contextlib import contextmanager
from pathlib import Path

from qauv.cosim.errors import ConfigurationError

#: Python type of each FMI 2.0 scalar type that the exports carry.
PYTHON_TYPES = {"Real": float, "Integer": int, "Boolean": bool}


def fmu_files(plan):
    """{instance: file name} under which an export stores each instance's FMU, one per distinct file."""
    files, sources = {}, {}
    for instance in plan.instances:
        fmu = instance.fmu.resolve()
        if sources.setdefault(fmu.name, fmu) != fmu:
            raise ConfigurationError(f"two different FMUs are named {fmu.name}: {sources[fmu.name]} and {fmu}")
        files[instance.name] = fmu.name
    return files


def literal(value):
    """The XML literal of a parameter value (exact for floats)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def parse_literal(kind, text, where):
    """The value of XML literal `text` of FMI type `kind`; ConfigurationError naming `where` if malformed."""
    if kind not in PYTHON_TYPES:
        raise ConfigurationError(f"{where}: type {kind} is not supported, expected one of {', '.join(PYTHON_TYPES)}")
    try:
        if kind == "Boolean":
            return {"true": True, "1": True, "false": False, "0": False}[text]
        return PYTHON_TYPES[kind](text)
    except (KeyError, TypeError, ValueError):
        raise ConfigurationError(f"{where}: {text!r} is not a {kind} value") from None


@contextmanager
def replacing(path):
    """Yield a scratch path beside `path` that replaces `path` when the block succeeds.

    OSError (no permission, a file where a folder should be, ...) becomes one ConfigurationError line.
    """
    path = Path(path)
    scratch = path.with_name(f".{path.name}.partial")
    existing = next(p for p in path.parents if p.exists())
    if not existing.is_dir():
        raise ConfigurationError(f"cannot write {path}: {existing} is not a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        yield scratch
        os.replace(scratch, path)
    except OSError as error:
        raise ConfigurationError(f"cannot write {path}: {error.strerror or error}") from None
    finally:
        if scratch.is_dir():
            shutil.rmtree(scratch, ignore_errors=True)
        elif scratch.exists():
            scratch.unlink()
