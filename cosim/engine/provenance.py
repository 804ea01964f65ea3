"""The facts of a run or a report: when, where, which code and which FMUs (docs/system-files.md §run.json).

`provenance()` makes them for every output that records them: run.json of a
run, run.json beside the paper's summary.csv and in a sweep's folder, and the
opening lines (`markdown`) of validation.md, sensitivity.md, robustness.md and
league.md. The `qauv` command names itself for them (`invoked`): its command
line, and whether it is a `--quick` run.
"""
from __future__ import annotations

import functools
import hashlib
import platform
import socket
import subprocess
from contextlib import contextmanager
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from qauv._version import __version__

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator, Mapping
    from os import PathLike
    from typing import Any

    from fmpy.model_description import ModelDescription

    from qauv.cosim.engine.plan import Plan

#: The packages whose versions are recorded besides qauv's.
PACKAGES = ("fmpy", "numpy", "pythonfmu")
#: The command and quick flag of the `qauv` command running in this process (`invoked`).
_INVOKED: dict[str, str | bool | None] = {}


@contextmanager
def invoked(command: str, quick: bool | None = None) -> Iterator[None]:
    """Within the block, provenance() records `command` (a command line) and `quick` unless given others.

    Parameters
    ----------
    command : str
    quick : bool, optional
        Whether the command runs with --quick; None where it has no such option.
    """
    previous = dict(_INVOKED)
    _INVOKED.update(command=command, quick=quick)
    try:
        yield
    finally:
        _INVOKED.clear()
        _INVOKED.update(previous)


def provenance(fmus: Mapping[str, str | PathLike[str]] | None = None,
               models: Mapping[str, ModelDescription] | None = None, command: str | None = None,
               system: str | None = None, quick: bool | None = None) -> dict[str, Any]:
    """The facts of a run or report made now by this process.

    Parameters
    ----------
    fmus : dict, optional
        {label (an instance name, or a file name): FMU path}; each FMU's SHA-256, GUID and version.
    models : dict, optional
        {label: fmpy ModelDescription} already read, to read no model description twice.
    command : str, optional
        The command line that made the output (default: that of `invoked`).
    system : str, optional
        What ran (a system file, "the paper's closed loop").
    quick : bool, optional
        Whether the output came from a `--quick` (smoke) run (default: that of `invoked`); None where there is no
        such option.

    Returns
    -------
    dict
        JSON-serialisable: started_utc (ISO 8601), host, qauv_version, git ({commit, dirty} when qauv runs
        from a git checkout, else None), python, packages ({name: version}), fmus ({label: {file, sha256,
        guid, version}}), then command, system and quick where given.
    """
    facts = {"started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"), "host": socket.gethostname(),
             "qauv_version": __version__, "git": checkout(), **_interpreter(),
             "fmus": {label: fmu_facts(path, (models or {}).get(label)) for label, path in (fmus or {}).items()}}
    given = {"command": _INVOKED.get("command") if command is None else command, "system": system,
             "quick": _INVOKED.get("quick") if quick is None else quick}
    return {**facts, **{key: value for key, value in given.items() if value is not None}}


def fmu_facts(path: str | PathLike[str], model: ModelDescription | None = None) -> dict[str, str | None]:
    """{file, sha256, guid, version} of the FMU at `path` (`model`: its model description, read if None).

    Parameters
    ----------
    path : str or pathlib.Path
    model : fmpy.model_description.ModelDescription, optional

    Returns
    -------
    dict
    """
    from fmpy import read_model_description  # inside: fmpy, numpy: qauv.cosim.cli imports this module at every command

    path = Path(path)
    model = model or read_model_description(str(path), validate=False)
    return {"file": str(path), "sha256": hashlib.sha256(path.read_bytes()).hexdigest(), "guid": model.guid,
            "version": model.version}


#: The folder of this module: in a checkout, inside it; installed, in site-packages.
HERE = Path(__file__).resolve().parent


@functools.lru_cache(maxsize=1)
def checkout(folder: Path = HERE) -> dict[str, str | bool] | None:
    """{commit, dirty} of the git checkout qauv is imported from; None for an installed copy or without git.

    Parameters
    ----------
    folder : pathlib.Path
        A folder of qauv's files (this module's).

    Returns
    -------
    dict or None
        dirty: tracked files differ from the commit.
    """
    if not any((parent / ".git").exists() for parent in (folder, *folder.parents)):
        return None  # in no git work tree (an installed copy outside any checkout): no git process to start

    def git(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, timeout=10)

    try:
        if git("ls-files", "--error-unmatch", "__init__.py").returncode != 0:
            return None
        head, status = git("rev-parse", "HEAD"), git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    if head.returncode != 0:
        return None
    return {"commit": head.stdout.strip(), "dirty": bool(status.stdout.strip())}


@functools.lru_cache(maxsize=1)
def _interpreter() -> dict[str, Any]:
    def installed(name: str) -> str | None:
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {"python": f"{platform.python_implementation()} {platform.python_version()}",
            "packages": {name: installed(name) for name in PACKAGES}}


def markdown(facts: Mapping[str, Any]) -> str:
    """The opening lines of a generated report: the facts of `provenance()` as a Markdown quote.

    Parameters
    ----------
    facts : dict
        As provenance() returns them.

    Returns
    -------
    str
        Lines ending with a blank line; the first says so when the report came from a `--quick` run.
    """
    git = facts["git"]
    code = f"qauv {facts['qauv_version']}" + (
        "" if git is None else f" (git {git['commit'][:12]}{', with uncommitted changes' if git['dirty'] else ''})")
    packages = ", ".join(f"{name} {v}" for name, v in facts["packages"].items())
    lines = ["> **A quick (smoke) run: its numbers are not the study's.**" if facts.get("quick") else None,
             f"> Generated {facts['started_utc']} on {facts['host']}"
             + (f" by `{facts['command']}`" if "command" in facts else "") + f"; {code}, {facts['python']}, "
             f"{packages}.",
             *(f"> {label}: {f['file']}, {_version(f)}, GUID {f['guid']}, SHA-256 {f['sha256']}."
               for label, f in facts["fmus"].items())]
    return ">\n".join(line + "\n" for line in lines if line is not None) + "\n"


def _version(facts: Mapping[str, Any]) -> str:
    """"version V" of an FMU's facts, or "no version" where its model description gives none."""
    return f"version {facts['version']}" if facts.get("version") else "no version"


def run_info(plan: Plan, columns: Iterable[tuple[str, str, str]],
             extra: Mapping[str, object] | None = None) -> dict[str, Any]:
    """run.json's content before the run: the facts (provenance()) and `extra` (dict), the columns [(name, unit,
    type)], the experiment, the FMUs of `plan` (qauv.cosim.engine.plan.Plan) with their settings, the connections."""
    return {
        **provenance({i.name: i.fmu for i in plan.instances}, {i.name: i.model for i in plan.instances}),
        **{key: value for key, value in (extra or {}).items() if value is not None},
        "columns": [{"name": n, "unit": u, "type": t} for n, u, t in columns],
        "start_time": plan.start_time, "stop_time": plan.stop_time, "step": plan.step,
        "coupling": plan.coupling, "order": plan.order,
        "instances": {i.name: {
            "fmu": str(i.fmu), "model": i.model.modelName, "guid": i.model.guid, "version": i.model.version,
            "generation_tool": i.model.generationTool,
            "parameters": {v.name: value for v, value in i.parameters},
            "inputs": {v.name: value for v, value in i.inputs},
            "input_table": None if i.table is None else {"file": str(i.table.path), "columns": list(i.table.names),
                                                         "interpolation": i.table.interpolation},
        } for i in plan.instances},
        "connections": [f"{c.source}.{c.source_variable} -> {c.target}.{c.target_variable}"
                        for c in plan.connections],
    }
