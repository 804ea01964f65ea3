"""The `qauv` command line: build, run, paper, linearize, export."""
import argparse
import sys


def _build(args):
    from fmus.build import BuildError, main as build

    try:
        for path in build(args.names, args.out):
            print(f"wrote {path}")
    except BuildError as error:
        print(f"qauv build: {error}", file=sys.stderr)
        return 1
    return 0


def parser():
    p = argparse.ArgumentParser(prog="qauv", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build fmus/QAUVPlant.fmu and fmus/QAUVController.fmu")
    b.add_argument("names", nargs="*", help="FMUs to build (default: all)")
    b.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    b.set_defaults(func=_build)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
