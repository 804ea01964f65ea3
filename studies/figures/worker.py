"""A child process that draws `qauv run`'s figures (qauv.studies.figures.plots.run_figures), started before the run.

Beside the simulation, most of `qauv run`'s time is matplotlib's: its import
(0.3-0.5 s of one core) and the five figures (about 0.6 s of CPU in all). A
FigureWorker is started when the command starts: the child imports
matplotlib on the other core while the master simulates on this one, and once
handed the result it draws the figures, part of them in a fork of itself
(run_figures). Its numpy runs with one BLAS thread
(qauv.cosim.engine.blas), so that the child forks with a single thread, and
the child runs without the cyclic garbage collector.

The child is this module run by path (like qauv.cosim.engine.csv_sink, so
that the working folder cannot shadow a module); its code is
qauv.studies.figures.worker_process. Protocol: one pickled job on its stdin,
(result, out_dir, limits, plant_only), the arguments of run_figures; one
pickled reply on its stdout: ("drawn", paths), ("missing", message) when
the result lacks a column that a figure needs, or ("full", message) when a
figure did not fit (qauv.errors.OutputError). Anything else (the child
could not start, died, or its figures raised) makes `figures` return None,
and the caller draws the figures itself.
"""
from __future__ import annotations

import contextlib
import gc
import pickle
import subprocess
import sys

if __name__ == "__main__":  # run by path: its folder must not shadow other modules (python -P)
    del sys.path[0]
    # the child draws one job and leaves by os._exit: the cyclic collector would only cost time, a tenth of its
    # imports and 7 % of its figures' CPU, for about 2 MB of garbage kept to the end
    gc.disable()

from qauv.cosim.engine.blas import one_thread_env  # noqa: E402
from qauv.errors import OutputError  # noqa: E402

TYPE_CHECKING = False  # typing.TYPE_CHECKING without loading typing; pyright and ruff take it as True
if TYPE_CHECKING:
    from pathlib import Path

    from qauv.cosim.engine.results import Result
    from qauv.studies.figures.data import FigureData


class FigureWorker:
    """The child process, started now; `figures(...)` hands it the result and returns what it drew."""

    def __init__(self) -> None:
        self.process: subprocess.Popen[bytes] | None
        try:
            # its own session: Ctrl-C at the terminal is the parent's to handle, which then ends the child
            self.process = subprocess.Popen([sys.executable, __file__], stdin=subprocess.PIPE,
                                            stdout=subprocess.PIPE, env=one_thread_env(), start_new_session=True)
        except OSError:
            self.process = None

    def figures(self, result: Result | FigureData, out_dir: Path, limits: tuple[float, float],
                plant_only: bool = False) -> list[Path] | None:
        """The paths of the figures the child drew into `out_dir` (arguments of plots.run_figures).

        Returns
        -------
        list of pathlib.Path or None
            None when the child did not draw them: it could not start or it failed (its error is on stderr).

        Raises
        ------
        qauv.cosim.engine.results.MissingColumn
            The result lacks a column a figure needs (the message names it).
        qauv.errors.OutputError
            A figure did not fit (the message names it).
        """
        if self.process is None:
            return None
        try:
            assert self.process.stdin is not None and self.process.stdout is not None  # both are pipes
            pickle.dump((result, out_dir, limits, plant_only), self.process.stdin, protocol=pickle.HIGHEST_PROTOCOL)
            self.process.stdin.close()
            kind, value = pickle.load(self.process.stdout)
        except (OSError, EOFError, pickle.UnpicklingError, ValueError):
            return None
        finally:
            self.close()
        if kind == "missing":
            from qauv.cosim.engine.results import MissingColumn  # inside: numpy; this module loads before it

            raise MissingColumn(value)
        if kind == "full":
            raise OutputError(value)
        return value

    def close(self) -> None:
        """End the child (at once: once it has replied, every figure is on disk)."""
        if self.process is None:
            return
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            assert stream is not None  # both are pipes
            with contextlib.suppress(OSError):  # a child that died leaves a broken pipe
                stream.close()


if __name__ == "__main__":  # the child
    from qauv.studies.figures.worker_process import main  # inside: the child's alone (matplotlib, numpy)

    main()
