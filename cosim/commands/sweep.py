"""`qauv sweep SPEC.toml`: run a campaign of cases on Dask workers; write DIR/cases.csv and figures.

SPEC.toml names the base system (the paper's closed loop, optionally with the
ocean-current FMU), the experiment, settings common to all cases, grid axes
and random draws (README.md, "qauv sweep"). DIR/cases.csv gets one row per
case as it finishes: its parameters, metrics, status, wall time and worker;
DIR/sweep.toml the spec as run; DIR/metrics_vs_<parameter>.png and
DIR/metrics.png the figures. Run again with the same DIR to finish an
interrupted sweep. Exit code 2: the spec was refused (nothing ran); a failing
case is a row with its error.
"""
from pathlib import Path

HELP = "run a campaign of cases (grid and random draws) on Dask; write DIR/cases.csv and figures"


def add_arguments(parser):
    parser.add_argument("spec", type=Path, help="sweep spec (TOML)")
    parser.add_argument("--out", type=Path, help="output folder (default: results/sweep/<SPEC name>)")
    add_settings_argument(parser)
    add_cluster_arguments(parser)


def add_settings_argument(parser):
    """--set, shared with `qauv robustness`."""
    parser.add_argument("--set", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                        help="a setting for every case, e.g. controller.controller_type=4 (repeatable)")


def add_cluster_arguments(parser):
    """--scheduler and --workers, shared with `qauv robustness`."""
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler (tcp://host:port or tls://..., security from Dask's "
                             "configuration); default: a local cluster")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: the cores)")


def run(args):
    from qauv.cosim.progress import ProgressBar
    from qauv.cosim.studies.sweep import run_sweep
    from qauv.cosim.studies.sweep_spec import load_spec, with_settings

    spec = with_settings(load_spec(args.spec), args.set)
    if not prepare([spec], args):
        return 1
    bar = ProgressBar(f"{args.spec.name} ")
    try:
        paths = run_sweep(spec, args.out or Path("results/sweep") / args.spec.stem, args.scheduler, args.workers, bar)
    finally:
        bar.close()
    for path in paths:
        print(f"wrote {path}")
    return 0


def prepare(specs, args):
    """Check --workers and build the package's FMUs the specs use when stale; False if a build failed."""
    import sys

    from qauv.cosim.studies.prebuild import build_stale
    from qauv.cosim.studies.sweep_spec import ConfigurationError, base_system
    from qauv.fmus.build import BuildError

    if args.workers is not None and args.workers < 1:
        raise ConfigurationError(f"--workers {args.workers}: expected at least 1")
    try:
        for spec in specs:
            build_stale(base_system(spec))
    except BuildError as error:
        print(f"qauv {args.command}: {error}", file=sys.stderr)
        return False
    return True
