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
are those of `qauv sweep` (docs/campaigns.md).
"""
from pathlib import Path

HELP = "run the robustness study (ocean current, model mismatch, thruster lag); write DIR/robustness.md"


def add_arguments(parser):
    from qauv.cosim.commands.sweep import add_cluster_arguments
    from qauv.cosim.studies.robustness import QUICK, STUDIES

    parser.add_argument("--out", type=Path, default=Path("results/robustness"),
                        help="output folder (default: results/robustness)")
    parser.add_argument("--study", action="append", choices=list(STUDIES),
                        help="run only this study (repeatable; default: all)")
    parser.add_argument("--stop-time", type=float, metavar="S",
                        help="length of every run in s (default 600; t_steady becomes at most S/2)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: {QUICK['stop_time']:g}-s runs, at most {QUICK['samples']} random samples")
    add_cluster_arguments(parser)


def run(args):
    from qauv.cosim.commands.output import check_out_dir
    from qauv.cosim.commands.sweep import prepare, summary_printer
    from qauv.cosim.progress import ProgressBar
    from qauv.cosim.studies.robustness import STUDIES, checked_studies, run_robustness, study_spec

    check_out_dir(args.out)
    names = args.study or list(STUDIES)
    if not prepare([study_spec(n) for n in names], args):
        return 1
    specs = checked_studies(names, args.stop_time, args.quick)
    bar = ProgressBar(f"{args.out} ", lines=True)
    try:
        paths = run_robustness(specs, args.out, args.scheduler, args.workers, bar, args.wait_workers,
                               summary_printer(bar))
    finally:
        bar.close()
    for path in paths:
        print(f"wrote {path}")
    return 0
