"""`qauv build`: build QAUVPlant.fmu, QAUVController.fmu, OceanCurrent.fmu and QAUVBaseline.fmu into DIR.

DIR defaults to fmus/, for handing them to other tools: the other commands find or build their FMUs in the FMU
folder (qauv.fmus.cache). Each from its sources (the baseline controller: docs/controllers.md §4).

It also compiles the installed qauv.plant and qauv.controller (see qauv.fmus.compile), which the
in-process loop and the linearisation then run.
"""
HELP = "build fmus/QAUVPlant.fmu, fmus/QAUVController.fmu, fmus/OceanCurrent.fmu and fmus/QAUVBaseline.fmu"


def add_arguments(parser):
    parser.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    parser.add_argument("--out", default="fmus", help="output folder (default: fmus)")


def run(args):
    from qauv.fmus.build import main as build
    from qauv.fmus.compile import compile_installed

    for path in build(args.names, args.out):
        print(f"wrote {path}")
    print(f"compiled the model code of this installation into {compile_installed()}")
    return 0
