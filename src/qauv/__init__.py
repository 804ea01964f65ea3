"""qauv: the quadrotor-like AUV of Cheng et al. (JMSE 2025) and its tracking controller as FMI 2.0 FMUs.

Subpackages: `qauv.plant` (the vehicle model), `qauv.controller` (the tracking
law), `qauv.ocean` (the ocean current), `qauv.fmus` (FMU packaging and build),
`qauv.cosim` (the co-simulation engine, system formats and the generic
commands), `qauv.studies` (the paper's application: scenario, validation,
sweeps, robustness, figures, the study commands); `qauv.cli` assembles the
`qauv` command. Importing qauv makes the model packages (qauv.plant,
qauv.controller, qauv.ocean, qauv.sensors, qauv.navigation) load their
compiled copy where `qauv build` made one for these sources (see
`qauv.fmus.packaging.compile`).

The main tasks are calls of `qauv` itself: `qauv.run`, `qauv.load_system`,
`qauv.paper_system`, `qauv.read_result`, `qauv.sweep`, `qauv.build`, `qauv.linearize`
(`qauv.api`, imported when one of them is first asked for).
"""
from __future__ import annotations

from ._version import __version__ as __version__
from .fmus.packaging.compile import use_compiled_model

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from typing import Any

use_compiled_model()

#: The names of qauv.api that qauv itself offers.
API = ("RunOutcome", "build", "linearize", "load_system", "paper_system", "read_result", "run", "sweep")


def __getattr__(name: str) -> Any:
    if name in API:
        from . import api  # inside: qauv.api loads the engine (numpy, fmpy), only when one of its calls is asked for

        return getattr(api, name)
    raise AttributeError(f"module 'qauv' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *API])
