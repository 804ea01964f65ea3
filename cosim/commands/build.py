"""`qauv build`: build fmus/QAUVPlant.fmu and fmus/QAUVController.fmu from the sources."""
import sys

HELP = "build fmus/QAUVPlant.fmu and fmus/QAUVController.fmu"


def add_arguments(parser):
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    parser.add_argument("--out", default="fmus", help="output folder (default: fmus)")


def run(args):
    from qauv.fmus.build import BuildError, main as build

    try:
        for path in build(args.names, args.out):
            print(f"wrote {path}")
    except BuildError as error:
        print(f"qauv build: {error}", file=sys.stderr)
        return 1
    return 0
