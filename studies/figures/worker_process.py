"""The figure worker's child process (qauv.studies.figures.worker): `qauv run`'s figures, drawn beside the simulation.

Imported by the child (worker.py run by path) as soon as it starts: it loads
matplotlib (through qauv.studies.figures.plots) while the parent simulates.
`main` then reads the one pickled job on stdin, the arguments of
plots.run_figures, draws the figures and writes one pickled reply on stdout
(the protocol: qauv.studies.figures.worker).
"""
from __future__ import annotations

import os
import pickle
import select
import sys

from qauv.cosim.engine.results import MissingColumn
from qauv.errors import OutputError
from qauv.studies.figures.plots import run_figures, warm_up


def main() -> None:
    """Draw the figures of the job on stdin; reply on stdout ("drawn", paths), ("missing", message) or ("full",
    message); nothing when stdin ends first (the parent did not ask for figures)."""
    if not select.select([sys.stdin], [], [], 0)[0]:  # no job yet: warm up while the parent simulates
        warm_up()
    try:
        job = pickle.load(sys.stdin.buffer)
    except EOFError:  # the parent ended without asking for figures
        return
    try:
        reply = ("drawn", run_figures(*job))
    except MissingColumn as error:
        reply = ("missing", str(error))
    except OutputError as error:
        reply = ("full", str(error))
    pickle.dump(reply, sys.stdout.buffer)
    sys.stdout.flush()
    # every figure is on disk: leave without the interpreter's clean-up of matplotlib's objects (a few tenths of a s)
    os._exit(0)
