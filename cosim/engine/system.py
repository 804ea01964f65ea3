"""The description of a co-simulated system: which FMUs, how connected, how stepped.

Read from a TOML file by `cosim.system_file` (and from SSP by the SSP import);
checked before anything runs by the master. Times in s.
"""
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Component:
    """One FMU instance: its name in the system, the FMU file and parameter values to apply."""

    name: str
    fmu: Path
    parameters: dict = field(default_factory=dict)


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

    components: list
    connections: list = None
    start_time: float = 0.0
    stop_time: float = 600.0
    step: float = 0.01
    coupling: str = "gauss-seidel"  # or "jacobi"
    order: list = None  # Gauss-Seidel stepping order of instance names; None: as listed
    record: list = None  # "instance.variable" names; None: every output of every instance
