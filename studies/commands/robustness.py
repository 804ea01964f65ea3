"""`qauv robustness`: the robustness study, four sweeps shipped with the package; DIR/robustness.md.

Studies (each the paper's 600-s scenario, Type 3, steady state from 100 s):
current (constant ocean current 0-0.5 m/s × 8 directions), gauss_markov
(Gauss-Markov currents around 0.2 m/s, 32 realisations), model (plant
parameters ±20 %, controller nominal, 64 samples), thruster_lag (T_thruster
0-0.5 s). Each runs as `qauv sweep` into DIR/<study>/ (cases.csv, sweep.toml,
figures); DIR/robustness.md has the metrics per factor (median and worst) and
what breaks first, generated from the numbers. Studies that need variables the
FMUs lack (the ocean-current FMU, T_thruster) are refused before anything runs
(exit code 2); choose others with --study. Each study ends with its line
`N cases: K ok, F failed, R not run → DIR/<study>/cases.csv`; the exit codes
are those of `qauv sweep` (docs/campaigns.md). --set applies a setting to every
study (e.g. controller.controller_type=4); --types 3 4 runs them all once per
controller type into DIR/type<N>/ and compares the types in DIR/comparison.md
and DIR/current.png (with V* of `qauv limit`). --sensing [SUITE] runs every study
with the sensors and the navigation filter between plant and controller (the
metrics from the plant's true states).
"""
import argparse
from pathlib import Path

from qauv.cosim.commands.output import check_out_dir
from qauv.cosim.commands.planning import add_sensing_option
from qauv.cosim.engine.settings import refuse_repeats
from qauv.cosim.progress import ProgressBar
from qauv.plant.limit import limit_speed
from qauv.studies.commands.sweep import (
    add_cluster_arguments,
    add_settings_argument,
    add_timeout_argument,
    prepare,
    summary_printer,
)
from qauv.studies.robustness.study import QUICK, STUDIES, check_quick, checked_studies, study_spec


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results/robustness"),
                        help="output folder (default: results/robustness)")
    parser.add_argument("--study", action="append", choices=list(STUDIES),
                        help="run only this study (repeatable; default: all)")
    parser.add_argument("--stop-time", type=float, metavar="S",
                        help="length of every run in s (default 600; t_steady becomes at most S/2)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: {QUICK['stop_time']:g}-s runs, at most {QUICK['samples']} random samples "
                             "(not with --stop-time)")
    parser.add_argument("--types", type=int, nargs="+", action="extend", choices=(1, 2, 3, 4), metavar="N",
                        help="run every study once per controller type into DIR/type<N>/ and compare them in "
                             "DIR/comparison.md and DIR/current.png (e.g. --types 3 4, or --types 3 --types 4)")
    add_sensing_option(parser)
    add_settings_argument(parser)
    add_cluster_arguments(parser)
    add_timeout_argument(parser)


def run(args: argparse.Namespace) -> int:
    from qauv.studies.robustness import campaign, comparison  # inside: distributed, pandas: not for --help

    check_out_dir(args.out)
    check_quick(args.stop_time, args.quick)
    for t in args.types or ():
        refuse_repeats([(f"--set {text}", text) for text in args.set] +
                       [(f"--types {t}", f"controller.controller_type={t}")])
    names = args.study or list(STUDIES)
    prepare([study_spec(n, sensing=args.sensing) for n in names], args)
    runs = {args.out: checked_studies(names, args.stop_time, args.quick, args.set, args.sensing)} \
        if not args.types else {
            args.out / f"type{t}": checked_studies(names, args.stop_time, args.quick,
                                                   [*args.set, f"controller.controller_type={t}"], args.sensing)
            for t in args.types}
    paths = []
    for out, specs in runs.items():
        bar = ProgressBar(f"{out} ", lines=True)
        try:
            paths += campaign.run_robustness(specs, out, args.scheduler, args.workers, bar, args.wait_workers,
                                    summary_printer(bar), args.case_timeout)
        finally:
            bar.close()
    if args.types:
        v_star = (limit_speed(), limit_speed(free_roll=True)) if "current" in names else (None, None)
        paths += comparison.write_comparison(args.out, comparison.type_tables(args.out, args.types, names), v_star)
    for path in paths:
        print(f"wrote {path}")
    return 0
