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
anything runs (exit code 2); a failing case is a row.
"""
from pathlib import Path

HELP = "rank controller FMUs on the robustness studies' cases; write DIR/league.csv, league.md and figures"


def add_arguments(parser):
    from qauv.cosim.commands.sweep import add_cluster_arguments
    from qauv.cosim.studies.league import CONTESTANT_FORM, DEFAULT_CONTESTANTS, QUICK_AXIS
    from qauv.cosim.studies.robustness import QUICK, STUDIES

    parser.add_argument("--controller", action="append", metavar=CONTESTANT_FORM,
                        help="a contestant (repeatable; default, in the FMU folder: " + " ".join(DEFAULT_CONTESTANTS)
                             + ")")
    parser.add_argument("--study", action="append", choices=list(STUDIES),
                        help="run only this study (repeatable; default: current and model)")
    parser.add_argument("--stop-time", type=float, metavar="S",
                        help="length of every run in s (default 600; t_steady becomes at most S/2)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: {QUICK['stop_time']:g}-s runs, at most {QUICK['samples']} random samples "
                             f"and {QUICK_AXIS} values per grid axis")
    parser.add_argument("--limit", type=Path, metavar="LIMIT.csv",
                        help="limit.csv of `qauv limit`: V* beside the break speeds in league.md and the figures")
    parser.add_argument("--out", type=Path, default=Path("results/compare"),
                        help="output folder (default: results/compare)")
    add_cluster_arguments(parser)


def run(args):
    import sys

    from qauv.cosim.progress import ProgressBar
    from qauv.cosim.studies.league import (check_league, default_contestants, league_specs, parse_contestant,
                                           run_league)
    from qauv.cosim.studies.league_report import v_star_from_limit
    from qauv.cosim.studies.prebuild import build_stale
    from qauv.cosim.studies.sweep_spec import base_system
    from qauv.cosim.engine.system import Component, System
    from qauv.errors import BuildError, ConfigurationError
    from qauv.plant import VehicleParameters

    if args.scheduler and args.workers:
        raise ConfigurationError(f"--workers {args.workers} is for the local cluster; the cluster at "
                                 f"{args.scheduler} has its own workers")
    if args.workers is not None and args.workers < 1:
        raise ConfigurationError(f"--workers {args.workers}: expected at least 1")
    if args.stop_time is not None and not args.stop_time > 0:
        raise ConfigurationError(f"--stop-time {args.stop_time!r}: expected a run length > 0 s")
    contestants = [parse_contestant(text) for text in args.controller or default_contestants()]
    specs = league_specs(args.study or ["current", "model"], args.stop_time, args.quick)
    try:
        for spec in specs.values():
            build_stale(base_system(spec))
        build_stale(System([Component(c.name, c.fmu) for c in contestants]))
    except BuildError as error:
        print(f"qauv {args.command}: {error}", file=sys.stderr)
        return 1
    contestants = check_league(contestants, specs)
    v_star = None
    if args.limit is not None:
        if not args.limit.is_file():
            raise ConfigurationError(f"--limit {args.limit}: no such file (expected limit.csv of `qauv limit`)")
        v_star = v_star_from_limit(args.limit, VehicleParameters().F_max)
    bar = ProgressBar(f"{args.out} ")
    try:
        paths = run_league(contestants, specs, args.out, args.scheduler, args.workers, bar, v_star=v_star)
    finally:
        bar.close()
    for path in paths:
        print(f"wrote {path}")
    return 0
