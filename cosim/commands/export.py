"""`qauv export`: hand a system to other tools as SSP, as an OSP configuration, or as one FMU.

  --ssp PATH.ssp       SSP 1.0 archive: SystemStructure.ssd (components, connectors,
                       connections, parameter values, default experiment) and the FMUs
  --osp DIR            DIR/OspSystemStructure.xml and the FMUs, for libcosim and cosim-cli
  --container PATH.fmu the closed loop as one FMI 2.0 co-simulation FMU (fmpy's container
                       FMU; its FMUs couple Jacobi-wise at the system's step)
  --standalone         pack standalone builds of the package's FMUs (their own Python runtime,
                       docs/standalone.md), built into the FMU folder's standalone/ when needed

With no SYSTEM: the default system of `qauv run` (the paper's closed loop;
with --ocean, its ocean current too; with --sensing [SUITE], the sensors and
the navigation filter between plant and controller), with the FMUs of the FMU folder
(--fmu-dir, $QAUV_FMU_DIR or the user cache), built when needed. SYSTEM is any file `qauv run` reads.
Exit code 2 when the system or a target path is unusable.
"""
from __future__ import annotations

import sys
from pathlib import Path

from qauv.cosim.commands.planning import add_sensing_option
from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.commands.running import planned
from qauv.cosim.formats import write_container, write_osp, write_ssp
from qauv.errors import ConfigurationError
from qauv.fmus.packaging.build import build_fmu, is_stale
from qauv.fmus.packaging.cache import fmu_dir
from qauv.fmus.packaging.sources import SLAVES

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    import argparse

    from qauv.cosim.engine.system import System


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("system", nargs="?", type=Path, help="system file; default: the paper's closed loop")
    parser.add_argument("--ocean", action="store_true", help="the paper's closed loop with the ocean current")
    add_sensing_option(parser)
    parser.add_argument("--ssp", type=Path, metavar="PATH.ssp", help="write an SSP archive")
    parser.add_argument("--osp", type=Path, metavar="DIR", help="write an OSP configuration into DIR")
    parser.add_argument("--container", type=Path, metavar="PATH.fmu", help="write one container FMU")
    parser.add_argument("--standalone", action="store_true",
                        help="pack standalone FMUs, which carry their own Python runtime (docs/standalone.md)")


def run(args: argparse.Namespace) -> int:
    """Write the system (args.system, else args.default_system) to each target asked; 0."""
    targets = [(write, path) for write, path in ((write_ssp, args.ssp), (write_osp, args.osp),
                                                  (write_container, args.container)) if path is not None]
    if not targets:
        raise ConfigurationError("nothing to export: give --ssp PATH.ssp, --osp DIR or --container PATH.fmu")
    plan = planned(args.system, args.default_system, args.ocean, build=_standalone if args.standalone else None,
                   sensing=args.sensing)
    for write, path in targets:
        print(f"wrote {write(plan, path)}")
    if args.container is not None and plan.coupling != "jacobi":
        print(f"note: inside {args.container} the FMUs couple Jacobi-wise, not {plan.coupling}", file=sys.stderr)
    return 0


def _standalone(system: System) -> None:
    """Build the system's stale FMUs, then point each of the package's FMUs in the FMU folder at its standalone
    build in the folder's standalone/ (built when missing or older than its sources, the packing code among
    them)."""
    build_stale(system)
    folder = fmu_dir().resolve()
    for component in system.components:
        fmu = Path(component.fmu)
        if fmu.resolve().parent != folder or fmu.stem not in SLAVES:
            continue
        own = folder / "standalone" / fmu.name
        if is_stale(fmu.stem, own.parent, standalone=True):
            print(f"building {own}", file=sys.stderr)
            build_fmu(fmu.stem, own.parent, standalone=True)
        component.fmu = own
