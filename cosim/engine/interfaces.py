"""Which interface of an FMU an instance uses, and for a Model Exchange instance the solver the master
integrates it with (docs/system-files.md; qauv.cosim.engine.model_exchange integrates)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from qauv.cosim.engine.names import refuse_unknown_keys
from qauv.errors import ConfigurationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from collections.abc import Mapping
    from pathlib import Path
    from typing import Any

    from fmpy.model_description import ModelDescription

#: The solvers the master integrates Model Exchange FMUs with.
SOLVERS = ("rk4", "euler", "cvode")
#: The interfaces a system may ask of an FMU.
INTERFACES = ("co-simulation", "model-exchange")


@dataclass(frozen=True)
class Solver:
    """How the master integrates one Model Exchange instance.

    name: one of SOLVERS; step: the fixed step in s (rk4, euler; None: the
    communication step) or CVode's largest step (None: unbounded); tolerance:
    CVode's relative tolerance, and the time (s) to which a fixed-step solver
    locates a state event.
    """

    name: str = "rk4"
    step: float | None = None
    tolerance: float = 1e-6


def interface_of(name: str, fmu: Path, model: ModelDescription, interface: str | None,
                 solver: Mapping[str, Any]) -> Solver | None:
    """The Solver of an instance integrated by the master, or None for a co-simulation one.

    Parameters
    ----------
    name : str
        The instance, for messages.
    fmu : pathlib.Path
        Its FMU file, for messages.
    model : fmpy.model_description.ModelDescription
    interface : str or None
        One of INTERFACES; None: co-simulation when the FMU has it, else Model Exchange.
    solver : dict
        {"name": one of SOLVERS, "step": s, "tolerance": > 0}, each optional.

    Returns
    -------
    Solver or None

    Raises
    ------
    qauv.errors.ConfigurationError
        An interface the FMU does not have or that does not exist, a solver for a co-simulation
        instance, an unknown solver, a step or tolerance that is not a number > 0.
    """
    where = f"instance {name}"
    has = {"co-simulation": model.coSimulation is not None, "model-exchange": model.modelExchange is not None}
    if interface is not None and interface not in INTERFACES:
        raise ConfigurationError(f"{where}: interface = {interface!r}: expected one of {', '.join(INTERFACES)}")
    chosen = interface or ("co-simulation" if has["co-simulation"] else "model-exchange")
    if not has[chosen]:
        offered = [i for i in INTERFACES if has[i]]
        raise ConfigurationError(f"{where}: {fmu} has no {chosen} interface (it offers: "
                                 f"{', '.join(offered) or 'none'})")
    if chosen == "co-simulation":
        if solver:
            raise ConfigurationError(f"{where}: solver = {solver!r} is for a Model Exchange instance; "
                                     "this one is co-simulation (set interface = \"model-exchange\")")
        return None
    refuse_unknown_keys(solver, ("name", "step", "tolerance"), f"{where}: solver")
    settings = Solver(**solver)
    if settings.name not in SOLVERS:
        raise ConfigurationError(f"{where}: solver {settings.name!r}: expected one of {', '.join(SOLVERS)}")
    for key in ("step", "tolerance"):
        value = getattr(settings, key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))
                                  or not math.isfinite(value) or value <= 0):
            raise ConfigurationError(f"{where}: solver {key} = {value!r}: expected a number > 0")
    return settings
