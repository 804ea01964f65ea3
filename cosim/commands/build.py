"""`qauv build`: build fmus/QAUVPlant.fmu, fmus/QAUVController.fmu and fmus/OceanCurrent.fmu from the sources."""
HELP = "build fmus/QAUVPlant.fmu, fmus/QAUVController.fmu and fmus/OceanCurrent.fmu"


def add_arguments(parser):
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    parser.add_argument("--out", default="fmus", help="output folder (default: fmus)")


def run(args):
    from qauv.fmus.build import main as build

    for path in build(args.names, args.out):
        print(f"wrote {path}")
    return 0
