"""What the system formats share: FMU file names, XML literals, connection ends, planning what was read, safe writing.

Readers parse a file into a System (`*_system`) and plan it once (`plan_read`),
so that each model description is read and checked once, exactly as the master
checks it; writers take that Plan. They read and write files and build
nothing. Problems raise ConfigurationError (exit code 2) with one line naming
the file and what is at fault.
"""
from __future__ import annotations

import os
import shutil
from contextlib import contextmanager
from pathlib import Path
from types import SimpleNamespace
from typing import TYPE_CHECKING

from qauv.cosim.engine.plan import coerce, make_plan
from qauv.cosim.engine.system import Connection
from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator, Mapping

    from fmpy.model_description import ModelDescription

    from qauv.cosim.engine.plan import Plan
    from qauv.cosim.engine.system import System

#: FMI 2.0 scalar types that the formats carry as parameter values.
LITERAL_TYPES = ("Real", "Integer", "Boolean")


def fmu_files(plan: Plan) -> dict[str, str]:
    """{instance: file name} under which an export stores each instance's FMU, one per distinct file."""
    files: dict[str, str] = {}
    sources: dict[str, Path] = {}
    for instance in plan.instances:
        fmu = instance.fmu.resolve()
        if sources.setdefault(fmu.name, fmu) != fmu:
            raise ConfigurationError(f"two different FMUs are named {fmu.name}: {sources[fmu.name]} and {fmu}")
        files[instance.name] = fmu.name
    return files


def literal(value: object) -> str:
    """The XML literal of a value: true/false for booleans, Python's exact repr for numbers."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def parse_literal(kind: str, text: str | None, where: str) -> float | int | bool | str:
    """The value of XML literal `text` of FMI type `kind` (parsed as the master parses values).

    ConfigurationError naming `where` if the type is not carried or the text is malformed.
    """
    if kind not in LITERAL_TYPES:
        raise ConfigurationError(f"{where}: type {kind} is not supported, expected one of {', '.join(LITERAL_TYPES)}")
    if kind == "Integer":  # of any width here (an FMI 3.0 Int64, UInt64): the plan checks it against its variable
        try:
            return int(text)  # pyright: ignore[reportArgumentType] (None: int's TypeError, as ever)
        except ValueError:
            raise ConfigurationError(f"{where} = {text!r}: expected a value of type Integer") from None
    return coerce(SimpleNamespace(type=kind), text, where)  # pyright: ignore[reportArgumentType] (coerce reads its type only)


def oriented(first: tuple[str, str], second: tuple[str, str],
             causality: Callable[[tuple[str, str]], str | None]) -> Connection:
    """The Connection between two (instance, variable) ends, from the output to the input.

    SSP and OSP connections may name either end first; `causality(end)` gives
    each end's causality (None if unknown). Ends that are not input then output
    keep their order, for the plan to check.
    """
    if causality(first) == "input" and causality(second) == "output":
        first, second = second, first
    return Connection(*first, *second)


def plan_read(path: str | os.PathLike[str], system: System,
              models: Mapping[Path, ModelDescription] | None = None) -> Plan:
    """The Plan of `system` read from `path`: the one check against its FMUs.

    models: the model descriptions the reader already read, by FMU path. A
    ConfigurationError of the check names `path`.
    """
    try:
        return make_plan(system, models)
    except ConfigurationError as error:
        raise ConfigurationError(f"{path}: {error}") from None


@contextmanager
def replacing(path: str | os.PathLike[str]) -> Iterator[Path]:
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
