"""`qauv compare`: a league of controller FMUs on the robustness studies' cases; DIR/league.csv, league.md, figures.

Each --controller NAME=PATH.fmu[:PARAM=VALUE,...] is a contestant: a
controller FMU (ours with parameter settings, or any other tool's) put in
place of the paper's controller, in the same closed loop (our plant, the ocean
FMU where a study needs it), through the same studies with the same cases and
seeds, on Dask as `qauv sweep` runs. Default contestants: the paper's law
(Type 3) and the baseline. DIR/league.csv has every case (contestant, study,
case, the swept parameters, the metrics, status), DIR/league.md the ranking
per study with the break speed of the current study beside V*,
DIR/league_<study>.png the figures; DIR/<contestant>/<study>/ the sweeps. Run
again with the same DIR to finish an interrupted league. A contestant that
does not fit the controller contract (docs/controllers.md) is refused before
anything runs; a failing case is a row. V* is that of --limit LIMIT.csv, else
computed as `qauv limit` computes it. Each sweep ends with its line `N cases:
K ok, F failed, R not run → DIR/<contestant>/<study>/cases.csv`, the league
with its total `… → DIR/league.csv`. Exit codes as `qauv sweep`'s
(docs/campaigns.md): 0 every case ran; 1 an FMU build failed; 2 refused,
nothing ran (a contestant, the output folder, DIR held by another campaign
or league, no worker within --wait-workers); 3 some cases not run (the league
stops at that sweep): run the same command to run them; 130 interrupted
(SIGINT), the rows so far kept. --sensing [SUITE] runs the league with the
sensors and the navigation filter between plant and contestant (ranked on the
plant's true states).
"""
import argparse
from dataclasses import replace
from pathlib import Path

from qauv.cosim.commands.output import check_out_dir
from qauv.cosim.commands.planning import add_sensing_option
from qauv.cosim.commands.prebuild import build_stale, our_fmu
from qauv.cosim.engine.system import Component, System
from qauv.cosim.progress import ProgressBar
from qauv.errors import ConfigurationError
from qauv.studies.commands.sweep import add_cluster_arguments, add_timeout_argument, prepare, summary_printer
from qauv.studies.league.contest import (
    CONTESTANT_FORM,
    DEFAULT_CONTESTANTS,
    QUICK_AXIS,
    check_league,
    default_contestants,
    league_specs,
    parse_contestant,
    run_league,
)
from qauv.studies.robustness.study import QUICK, STUDIES, check_quick


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--controller", action="append", metavar=CONTESTANT_FORM,
                        help="a contestant (repeatable; default, in the FMU folder: " + " ".join(DEFAULT_CONTESTANTS)
                             + ")")
    parser.add_argument("--study", action="append", choices=list(STUDIES),
                        help="run only this study (repeatable; default: current and model)")
    parser.add_argument("--stop-time", type=float, metavar="S",
                        help="length of every run in s (default 600; t_steady becomes at most S/2)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: {QUICK['stop_time']:g}-s runs, at most {QUICK['samples']} random samples "
                             f"and {QUICK_AXIS} values per grid axis (not with --stop-time)")
    parser.add_argument("--limit", type=Path, metavar="LIMIT.csv",
                        help="limit.csv of `qauv limit`: V* beside the break speeds in league.md and the figures "
                             "(default: computed as `qauv limit` does)")
    parser.add_argument("--out", type=Path, default=Path("results/compare"),
                        help="output folder (default: results/compare)")
    add_sensing_option(parser)
    add_cluster_arguments(parser)
    add_timeout_argument(parser)


def run(args: argparse.Namespace) -> int:
    from qauv.studies.league.report import v_star  # inside: pandas, matplotlib, scipy: not for `qauv compare --help`

    out = check_out_dir(args.out)
    if args.stop_time is not None and not args.stop_time > 0:
        raise ConfigurationError(f"--stop-time {args.stop_time!r}: expected a run length > 0 s")
    check_quick(args.stop_time, args.quick)
    contestants = [parse_contestant(text) for text in args.controller or default_contestants()]
    contestants = [replace(c, fmu=our_fmu(c.fmu)) for c in contestants]
    specs = league_specs(args.study or ["current", "model"], args.stop_time, args.quick, args.sensing)
    prepare(list(specs.values()), args)
    build_stale(System([Component(c.name, c.fmu) for c in contestants]))  # the contestants built from our sources
    contestants = check_league(contestants, specs)
    speeds = v_star(args.limit) if "current" in specs else None
    bar = ProgressBar(f"{out} ", lines=True)
    try:
        paths = run_league(contestants, specs, out, args.scheduler, args.workers, bar, v_star=speeds,
                           wait_workers=args.wait_workers, summary=summary_printer(bar),
                           case_timeout=args.case_timeout)
    finally:
        bar.close()
    for path in paths:
        print(f"wrote {path}")
    return 0
