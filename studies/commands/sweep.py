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
from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from pathlib import Path

from qauv.cosim.commands.output import check_out_dir
from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.progress import ProgressBar
from qauv.errors import ConfigurationError
from qauv.studies.campaigns import WAIT_WORKERS
from qauv.studies.campaigns.case_process import FACTOR, FLOOR
from qauv.studies.campaigns.sweep_spec import SweepSpec, base_system, load_spec, with_settings


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", type=Path, help="sweep spec (TOML)")
    parser.add_argument("--out", type=Path, help="output folder (default: results/sweep/<SPEC name>)")
    add_settings_argument(parser)
    add_cluster_arguments(parser)
    add_timeout_argument(parser)


def add_settings_argument(parser: argparse.ArgumentParser) -> None:
    """--set, shared with `qauv robustness`."""
    parser.add_argument("--set", action="append", default=[], metavar="INSTANCE.NAME=VALUE",
                        help="a setting for every case, e.g. controller.controller_type=4 (repeatable)")


def add_timeout_argument(parser: argparse.ArgumentParser) -> None:
    """--case-timeout, shared with `qauv robustness` and `qauv compare`."""
    parser.add_argument("--case-timeout", type=float, metavar="S",
                        help=f"wall-time limit of each case in s; past it the case's process is killed and the case "
                             f"is a row with status timeout (default: {FLOOR:g} s until its first 1,000 steps are "
                             f"done, then {FACTOR:g} times its projected run time, at least {FLOOR:g} s)")


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """--scheduler, --workers and --wait-workers, shared with `qauv robustness` and `qauv paper`."""
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="a running Dask scheduler (tcp://host:port or tls://..., security from Dask's "
                             "configuration); default: a local cluster")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: the cores)")
    parser.add_argument("--wait-workers", type=float, default=WAIT_WORKERS, metavar="S",
                        help=f"seconds to wait for a first worker before giving up (default {WAIT_WORKERS:g})")


def run(args: argparse.Namespace) -> int:
    from qauv.studies.campaigns.sweep import run_sweep  # inside: distributed (a second), not for `qauv sweep --help`

    spec = with_settings(load_spec(args.spec), args.set)
    out = check_out_dir(args.out or Path("results/sweep") / args.spec.stem)
    prepare([spec], args)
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


def prepare(specs: Sequence[SweepSpec], args: argparse.Namespace) -> None:
    """Check --workers and --wait-workers; build the FMUs the specs use when stale.

    Raises
    ------
    qauv.errors.ConfigurationError
        An option out of its range.
    qauv.errors.BuildError
        A build failed (exit code 1).
    """
    if args.workers is not None and args.workers < 1:
        raise ConfigurationError(f"--workers {args.workers}: expected at least 1")
    if not args.wait_workers > 0:
        raise ConfigurationError(f"--wait-workers {args.wait_workers:g}: expected a number of seconds > 0")
    timeout = getattr(args, "case_timeout", None)
    if timeout is not None and not 0 < timeout < float("inf"):
        raise ConfigurationError(f"--case-timeout {timeout:g}: expected a number of seconds > 0")
    for spec in specs:
        build_stale(base_system(spec), by_name=False)  # the spec's fmu_dir names its FMUs' folder


def summary_printer(bar: ProgressBar) -> Callable[[object], None]:
    """print, after clearing the progress bar `bar` (the closing line of each sweep, as it ends)."""
    def summary(tally: object) -> None:
        bar.close()
        print(tally)
    return summary
