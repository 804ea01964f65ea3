"""`qauv paper`: reproduce the paper's Section 5 with the FMUs in fmus/ (built first when missing or stale).

Runs Types 1-3 (Figs. 6-10), Type 3 at spiral rates 0.004π, 0.006π, 0.008π
and 0.01π rad/s (Fig. 8d), δ = -0.1 with and without sgn(δ) (Fig. 11) and
Type 3 without anti-windup (Fig. 12), in parallel processes. Writes
DIR/runs/<run>/result.csv, DIR/fig6_path.png .. DIR/fig12_antiwindup.png and
DIR/summary.csv (per run: max |e_x|, |e_y|, |e_z| in m over the run and after
the transient).
"""
from pathlib import Path

HELP = "reproduce the paper's Section 5: Figs. 6-12 and summary.csv"


def add_arguments(parser):
    parser.add_argument("--out", type=Path, default=Path("results/paper"),
                        help="output folder (default: results/paper)")
    parser.add_argument("--stop-time", type=float, default=600.0, metavar="S",
                        help="length of every run in s (default: the paper's 600)")
    parser.add_argument("--jobs", type=int, metavar="N", help="parallel runs (default: the cores, at most 2)")


def run(args):
    from qauv.cosim.studies.paper import run_campaign
    from qauv.cosim.studies.prebuild import build_stale
    from qauv.cosim.studies.scenario import paper_system

    build_stale(paper_system())
    for path in run_campaign(args.out, args.stop_time, args.jobs):
        print(f"wrote {path}")
    return 0
