"""`qauv sweep SPEC.toml`: run a campaign of cases on Dask workers; write DIR/cases.csv and figures.

SPEC.toml names the base system (the paper's closed loop, optionally with the
ocean-current FMU), the experiment, settings common to all cases, grid axes
and random draws (docs/campaigns.md). DIR/cases.csv gets one row per
case as it finishes: its parameters, metrics, status, wall time and worker;
DIR/sweep.toml the spec as run; DIR/metrics_vs_<parameter>.png and
DIR/metrics.png the figures. Run again with the same DIR to finish an
interrupted sweep. It ends with one line `N cases: K ok, F failed, R not run →
DIR/cases.csv`. Exit codes (docs/campaigns.md): 0 every case ran (a case the
model failed is a row with its error); 1 an FMU build failed; 2 refused,
nothing ran (the spec, DIR held by another campaign, no worker within
--wait-workers, a worker at other versions, TLS settings); 3 some cases not
run (a lost scheduler or worker): run the same command to run them; 130
interrupted (SIGINT), the rows so far kept.
"""
from pathlib import Path

HELP = "run a campaign of cases (grid and random draws) on Dask; write DIR/cases.csv and figures"


def add_arguments(parser):
    parser.add_argument("spec", type=Path, help="sweep spec (TOML)")
    parser.add_argument("--out", type=Path, help="output folder (default: results/sweep/<SPEC name>)")
    add_settings_argument(parser)
    add_cluster_arguments(parser)
    add_timeout_argument(parser)


def add_settings_argument(parser):
    """--set, shared with `qauv robustness`."""
    parser.add_argument("--set", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                        help="a setting for every case, e.g. controller.controller_type=4 (repeatable)")


def add_timeout_argument(parser):
    """--case-timeout, shared with `qauv robustness` and `qauv compare`."""
    from qauv.studies.campaigns.case_process import FACTOR, FLOOR

    parser.add_argument("--case-timeout", type=float, metavar="S",
                        help=f"wall-time limit of each case in s; past it the case's process is killed and the case "
                             f"is a row with status timeout (default: {FLOOR:g} s until its first 1,000 steps are "
                             f"done, then {FACTOR:g} times its projected run time, at least {FLOOR:g} s)")


def add_cluster_arguments(parser):
    """--scheduler, --workers and --wait-workers, shared with `qauv robustness` and `qauv paper`."""
    from qauv.studies.campaigns.cluster import WAIT_WORKERS

    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler (tcp://host:port or tls://..., security from Dask's "
                             "configuration); default: a local cluster")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: the cores)")
    parser.add_argument("--wait-workers", type=float, default=WAIT_WORKERS, metavar="S",
                        help=f"seconds to wait for a first worker before giving up (default {WAIT_WORKERS:g})")


def run(args):
    from qauv.cosim.commands.output import check_out_dir
    from qauv.cosim.progress import ProgressBar
    from qauv.studies.campaigns.sweep import run_sweep
    from qauv.studies.campaigns.sweep_spec import load_spec, with_settings

    spec = with_settings(load_spec(args.spec), args.set)
    out = check_out_dir(args.out or Path("results/sweep") / args.spec.stem)
    if not prepare([spec], args):
        return 1
    bar = ProgressBar(f"{args.spec.name} ", lines=True)
    lines = []
    try:
        paths = run_sweep(spec, out, args.scheduler, args.workers, bar, args.wait_workers, lines.append,
                          case_timeout=args.case_timeout)
    finally:
        bar.close()
    for path in paths:
        print(f"wrote {path}")
    print(*lines, sep="\n")
    return 0


def prepare(specs, args):
    """Check --workers and --wait-workers; build the FMUs the specs use when stale; False if a build failed."""
    import sys

    from qauv.cosim.commands.prebuild import build_stale
    from qauv.errors import BuildError, ConfigurationError
    from qauv.studies.campaigns.sweep_spec import base_system

    if args.workers is not None and args.workers < 1:
        raise ConfigurationError(f"--workers {args.workers}: expected at least 1")
    if not args.wait_workers > 0:
        raise ConfigurationError(f"--wait-workers {args.wait_workers:g}: expected a number of seconds > 0")
    timeout = getattr(args, "case_timeout", None)
    if timeout is not None and not 0 < timeout < float("inf"):
        raise ConfigurationError(f"--case-timeout {timeout:g}: expected a number of seconds > 0")
    try:
        for spec in specs:
            build_stale(base_system(spec), by_name=False)  # the spec's fmu_dir names its FMUs' folder
    except BuildError as error:
        print(f"qauv {args.command}: {error}", file=sys.stderr)
        return False
    return True


def summary_printer(bar):
    """print, after clearing the progress bar `bar` (the closing line of each sweep, as it ends)."""
    def summary(tally):
        bar.close()
        print(tally)
    return summary
