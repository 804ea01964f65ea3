"""The paper's closed loop as the default system of the generic commands (`qauv run`, `qauv export`; qauv.cli);
what `qauv run` writes beside its result is qauv.studies.run.outputs'."""
from __future__ import annotations

from typing import TYPE_CHECKING

from qauv.cosim.commands.planning import DefaultSystem
from qauv.errors import ConfigurationError
from qauv.sensors import SUITES
from qauv.studies.scenario import paper_system

if TYPE_CHECKING:
    from qauv.cosim.engine.system import System


def _system(ocean: bool) -> System:
    """The paper's closed loop (qauv.studies.scenario.paper_system), with the ocean current's defaults if `ocean`."""
    return paper_system(ocean={} if ocean else None)


def _sensing(ocean: bool, name: str) -> System:
    """The paper's closed loop with the sensing loop of suite `name` (qauv.sensors.SUITES)."""
    if name not in SUITES:
        raise ConfigurationError(f"--sensing {name!r}: no such suite (expected one of {', '.join(SUITES)})")
    return paper_system(ocean={} if ocean else None, sensing=dict(SUITES[name]))


#: The paper's closed loop (docs/model.md §6).
PAPER = DefaultSystem("the paper's closed loop", _system, sensing=_sensing)
