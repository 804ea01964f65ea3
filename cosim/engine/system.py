"""The description of a co-simulated system: which FMUs, how connected, how stepped.

Read from a TOML file by `cosim.system_file` (and from SSP by the SSP import);
checked before anything runs by the master. Times in s; a time left None is
taken from the FMUs' DefaultExperiment (see `cosim.engine.plan`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from typing import Any

#: How the master couples the FMUs: all read before any steps (jacobi), or each stepped in turn on the inputs of
#: the step just taken (gauss-seidel, in System.order).
COUPLINGS = ("jacobi", "gauss-seidel")


@dataclass
class Component:
    """One FMU instance: its name in the system, the FMU file, parameter values and unconnected inputs.

    `parameters` may also name inputs (as `--set` does): those are held at the
    value given, like `inputs`. `input_table`: a CSV file of columns `time` and
    input names, applied at every communication point with `interpolation`
    ("linear" or "hold"; Integer, Boolean and Enumeration columns are always held).
    """

    name: str
    fmu: Path
    parameters: dict[str, Any] = field(default_factory=dict)
    inputs: dict[str, Any] = field(default_factory=dict)  # input name -> constant value
    input_table: Path | None = None
    interpolation: str = "linear"
    interface: str | None = None  # "co-simulation" or "model-exchange"; None: co-simulation if the FMU has it
    solver: dict[str, Any] = field(default_factory=dict)  # Model Exchange: name, step, tolerance


@dataclass(frozen=True)
class Connection:
    """Output `source_variable` of instance `source` feeds input `target_variable` of `target`."""

    source: str
    source_variable: str
    target: str
    target_variable: str


@dataclass
class System:
    """Components, connections (None: connect outputs to inputs of the same name) and the experiment."""

    components: list[Component]
    connections: list[Connection] | None = None
    start_time: float | None = None
    stop_time: float | None = None
    step: float | None = None
    coupling: str = "gauss-seidel"  # one of COUPLINGS
    order: list[str] | None = None  # Gauss-Seidel stepping order of instance names; None: as listed
    record: list[str] | None = None  # "instance.variable" names; None: every output of every instance
