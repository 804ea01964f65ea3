"""`qauv build`: build the package's FMUs into DIR: QAUVPlant, QAUVPlantLag, QAUVController, OceanCurrent,
QAUVBaseline, QAUVBridge, QAUVSensors and QAUVNavigation (.fmu).

DIR defaults to fmus/ (fmus/fmi3/ with `--fmi-version 3`, docs/fmi3.md), for handing them to other tools: the
other commands find or build their FMUs in the FMU folder (qauv.fmus.packaging.cache). Each from its sources
(the baseline controller: docs/controllers.md §4). With `--standalone`, FMUs that carry their own Python runtime
(fmus/standalone by default, docs/standalone.md).

It also compiles the installed model packages (qauv.plant, qauv.controller, qauv.ocean, qauv.sensors,
qauv.navigation; see qauv.fmus.packaging.compile), which the in-process loops and the linearisation then run.
"""
from __future__ import annotations

from qauv.fmus.packaging.build import main as build
from qauv.fmus.packaging.compile import compile_installed

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    import argparse

#: Default output folder per FMI version, for handing the FMUs to other tools.
DEFAULT_OUT = {2: "fmus", 3: "fmus/fmi3"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    parser.add_argument("--out", default=None, help="output folder (default: fmus, or fmus/fmi3 for FMI 3.0)")
    parser.add_argument("--fmi-version", type=int, choices=sorted(DEFAULT_OUT), default=2,
                        help="FMI version of the FMUs: 2 (default) or 3 (co-simulation, docs/fmi3.md)")
    parser.add_argument("--standalone", action="store_true",
                        help="FMUs that carry their own Python runtime, isolated from the host's (docs/standalone.md); "
                             "default folder: DIR/standalone")


def run(args: argparse.Namespace) -> int:
    """Build the FMUs into their folder and compile the model code; 0."""
    out = args.out or DEFAULT_OUT[args.fmi_version] + ("/standalone" if args.standalone else "")
    for path in build(args.names, out, args.fmi_version, args.standalone):
        print(f"wrote {path}")
    print(f"compiled the model code of this installation into {compile_installed()}")
    return 0
