"""Read a system description (TOML) and plan it.

    start_time = 0.0                # s; start_time, stop_time, step: default from the
    stop_time = 600.0               # s  FMUs' DefaultExperiment (see cosim.engine.plan)
    step = 0.01                     # s, communication step
    coupling = "gauss-seidel"       # or "jacobi"
    order = ["controller", "plant"] # Gauss-Seidel stepping order (default: as listed)
    record = ["plant.x"]            # default: every output of every instance

    [components.plant]
    fmu = "fmus/QAUVPlant.fmu"      # relative to this file
    parameters = { x_init = 40.0 }
    inputs = { F1 = 10.0 }          # unconnected inputs held constant, or a table:
    # inputs = "thrust.csv"         # columns time, <input>...; relative to this file
    # interpolation = "linear"      # or "hold" (see cosim.engine.input_table)
    # interface = "model-exchange"  # default: co-simulation when the FMU has it
    # solver = { name = "rk4", step = 0.001 }  # Model Exchange: rk4, euler or cvode
    #                                           # (docs/model-exchange.md)

    [[connections]]                 # default: outputs feed the inputs of the same name
    from = "controller.F1"
    to = "plant.F1"

    [output]                        # what `qauv run` writes besides result.csv (its options
    mcap = true                     # of the same names; see output_table)

Every key is optional except the components and their `fmu`. Unknown keys are
refused so that a misspelt one does not pass silently.
"""
from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qauv.cosim.engine.names import refuse_unknown_keys
from qauv.cosim.engine.system import Component, Connection, System
from qauv.cosim.formats.exchange import plan_read
from qauv.errors import ConfigurationError

if sys.version_info >= (3, 11):
    import tomllib
else:  # tomli, tomllib's original, is a dependency on Python 3.10 only (pyproject.toml)
    import tomli as tomllib  # pyright: ignore[reportMissingImports] (pyright checks as 3.10; 3.11+ installs no tomli)

if TYPE_CHECKING:
    from os import PathLike

    from qauv.cosim.engine.plan import Plan

_NUMBERS = ("start_time", "stop_time", "step")
_LISTS = ("order", "record")
_TOP = set(_NUMBERS + _LISTS) | {"coupling", "components", "connections", "output"}


def read_toml(path: str | PathLike[str]) -> Plan:
    """The Plan of a TOML system file (the System of `toml_system`, planned).

    Parameters
    ----------
    path : path-like
        The .toml file; relative FMU paths are taken from its folder.

    Returns
    -------
    qauv.cosim.engine.plan.Plan

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the file and the key or value at fault.
    """
    return plan_read(path, *toml_system(path))


def toml_system(path: str | PathLike[str]) -> tuple[System, None]:
    """The System of a TOML system file, not yet planned.

    Parameters
    ----------
    path : path-like
        The .toml file; relative FMU paths are taken from its folder.

    Returns
    -------
    tuple
        (qauv.cosim.engine.system.System, None): no model description is read.

    Raises
    ------
    qauv.errors.ConfigurationError
        Naming the file and the key or value at fault.
    """
    return _system(Path(path)), None


def output_table(path: str | PathLike[str]) -> dict[str, Any]:
    """The [output] table of a TOML system file ({} without one): the command that runs it checks its keys.

    Parameters
    ----------
    path : path-like
        The .toml file.

    Returns
    -------
    dict

    Raises
    ------
    qauv.errors.ConfigurationError
        The file cannot be read, or [output] is not a table.
    """
    return _table(_read(Path(path)), "output", path)


def _read(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise ConfigurationError(f"system file {path} does not exist") from None
    except OSError as error:
        raise ConfigurationError(f"system file {path}: {error.strerror}: expected a file this user may read") from None
    except tomllib.TOMLDecodeError as error:
        raise ConfigurationError(f"system file {path}: {error}") from None


def _system(path):
    data = _read(path)
    refuse_unknown_keys(data, _TOP, f"{path}")
    components = [_component(name, table, path) for name, table in _table(data, "components", path).items()]
    if not components:
        raise ConfigurationError(f"{path}: no [components.<name>] table")
    system = System(components=components)
    for key in _NUMBERS:
        if key in data:
            setattr(system, key, _number(data[key], key, path))
    if "coupling" in data:
        system.coupling = _typed(data["coupling"], str, "coupling", path)
    for key in _LISTS:
        if key in data:
            setattr(system, key, [_typed(v, str, f"{key} entry", path) for v in _typed(data[key], list, key, path)])
    if "connections" in data:
        system.connections = [_connection(c, path) for c in _typed(data["connections"], list, "connections", path)]
    return system


def _component(name, table, path):
    where = f"{path}: components.{name}"
    table = _typed(table, dict, f"components.{name}", path)
    refuse_unknown_keys(table, {"fmu", "parameters", "inputs", "interpolation", "interface", "solver"}, where)
    if "fmu" not in table:
        raise ConfigurationError(f"{where}: no `fmu` (path of the FMU file)")
    fmu = Path(_typed(table["fmu"], str, f"components.{name}.fmu", path))
    component = Component(name=name, fmu=_relative(fmu, path), parameters=dict(_table(table, "parameters", path)))
    inputs = table.get("inputs", {})
    if isinstance(inputs, str):
        component.input_table = _relative(Path(inputs), path)
    else:
        component.inputs = dict(_typed(inputs, dict, f"components.{name}.inputs (a table or a CSV file name)", path))
    if "interpolation" in table:
        if component.input_table is None:
            raise ConfigurationError(f"{where}: `interpolation` is for an input table (inputs = \"file.csv\")")
        component.interpolation = _typed(table["interpolation"], str, f"components.{name}.interpolation", path)
    if "interface" in table:
        component.interface = _typed(table["interface"], str, f"components.{name}.interface", path)
    if "solver" in table:
        component.solver = dict(_typed(table["solver"], dict, f"components.{name}.solver", path))
    return component


def _relative(file, path):
    """`file` as given when absolute, else relative to the folder of the system file `path`."""
    return file if file.is_absolute() else path.parent / file


def _connection(entry, path):
    entry = _typed(entry, dict, "connections entry", path)
    refuse_unknown_keys(entry, {"from", "to"}, f"{path}: connection {entry}")
    ends = []
    for key in ("from", "to"):
        text = _typed(entry.get(key), str, f"connection `{key}`", path)
        instance, dot, variable = text.partition(".")
        if not dot or not instance or not variable:
            raise ConfigurationError(f"{path}: connection {key} = {text!r}: expected \"instance.variable\"")
        ends += [instance, variable]
    return Connection(*ends)


def _table(data, key, path):
    return _typed(data.get(key, {}), dict, key, path)


def _number(value, key, path):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigurationError(f"{path}: {key} = {value!r}: expected a number (s)")
    return float(value)


def _typed(value, kind, what, path):
    if not isinstance(value, kind):
        raise ConfigurationError(f"{path}: {what} = {value!r}: expected a {kind.__name__}")
    return value

