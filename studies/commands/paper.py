"""`qauv paper`: reproduce the paper's Section 5 with the FMUs of the FMU folder (built there when needed).

Runs Types 1-3 (Figs. 6-10), Type 3 at spiral rates 0.004π, 0.006π, 0.008π
and 0.01π rad/s (Fig. 8d), δ = -0.1 with and without sgn(δ) (Fig. 11) and
Type 3 without anti-windup (Fig. 12), in parallel processes. Writes
DIR/runs/<run>/result.csv, DIR/fig6_path.png .. DIR/fig12_antiwindup.png,
DIR/summary.csv (per run: max |e_x|, |e_y|, |e_z| in m over the run and after
the transient) and DIR/validation.md (the paper's Table 2 beside ours, each
claim of Section 5 judged by its criterion), and prints validation.md.

With --validate it then runs the sensitivity study of the choices the paper
leaves unstated (initial state, κ, Type 2's derivative, step) on Dask into
DIR/sensitivity/ and writes DIR/sensitivity/sensitivity.md; --docs FILE puts
both reports into FILE's generated sections and its figures beside it.
"""
import argparse
from pathlib import Path

from qauv.cosim.commands.output import check_out_dir
from qauv.cosim.commands.prebuild import build_stale
from qauv.cosim.progress import ProgressBar
from qauv.errors import ConfigurationError
from qauv.studies.commands.sweep import add_cluster_arguments, prepare, summary_printer
from qauv.studies.paper.sensitivity import QUICK_STOP, STUDIES, study_specs
from qauv.studies.paper.study import run_campaign
from qauv.studies.paper.validation_docs import update_docs
from qauv.studies.robustness.study import check_quick
from qauv.studies.scenario import paper_system


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results/paper"),
                        help="output folder (default: results/paper)")
    parser.add_argument("--stop-time", type=float, metavar="S",
                        help="length of every run in s (default: the paper's 600)")
    parser.add_argument("--jobs", type=int, metavar="N", help="parallel runs (default: the cores, at most 2)")
    parser.add_argument("--validate", action="store_true",
                        help="also run the sensitivity study into DIR/sensitivity/ (sweeps on Dask)")
    parser.add_argument("--study", action="append", choices=list(STUDIES),
                        help="with --validate: run only this study (repeatable; default: all)")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: every run {QUICK_STOP:g} s (not with --stop-time)")
    parser.add_argument("--docs", type=Path, metavar="FILE",
                        help="with --validate: rewrite FILE's generated sections (e.g. docs/validation.md) "
                             "and copy the figures into FILE's figures/ folder")
    add_cluster_arguments(parser)


def run(args: argparse.Namespace) -> int:
    if args.docs and not args.validate:
        raise ConfigurationError(f"--docs {args.docs}: needs --validate")
    if args.study and not args.validate:
        raise ConfigurationError(f"--study {' '.join(args.study)}: needs --validate (the studies are its sensitivity "
                                 "study)")
    check_out_dir(args.out)
    check_quick(args.stop_time, args.quick, QUICK_STOP)
    stop_time = QUICK_STOP if args.quick else args.stop_time
    specs = [spec for name in args.study or STUDIES for _, spec in study_specs(name)]
    build_stale(paper_system())
    paths = run_campaign(args.out, stop_time or 600.0, args.jobs)
    for path in paths:
        print(f"wrote {path}")
    print(paths[-1].read_text())
    if args.validate:
        return _validate(args, stop_time, specs)
    return 0


def _validate(args: argparse.Namespace, stop_time: float | None, specs: list) -> int:
    from qauv.studies.paper.sensitivity_campaign import run_sensitivity  # inside: distributed, pandas: not for --help

    prepare(specs, args)
    bar = ProgressBar(f"{args.out / 'sensitivity'} ", lines=True)
    try:
        paths = run_sensitivity(args.out / "sensitivity", args.study, stop_time, args.scheduler, args.workers, bar,
                                args.wait_workers, summary_printer(bar))
    finally:
        bar.close()
    if args.docs:
        paths += update_docs(args.docs, args.out / "validation.md", paths[0])
    for path in paths:
        print(f"wrote {path}")
    return 0
