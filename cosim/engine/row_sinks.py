"""Where the master's rows go besides result.csv: a coarser output grid, and observers that see every row.

A run of hours at a small step has millions of communication points: the
master hands every chunk of rows to one writer (`Master.run`), and these
wrappers decide what reaches result.csv and what else sees the rows, so
that nothing in memory grows with the number of steps:

- `EveryNth` passes every n-th communication point (0, n, 2n, ...) and the last
  one to the file (`--output-interval`, a multiple of the step);
- `Observed` hands every block, before any thinning, to observers (the
  figures' decimated data, the tracking summary, a ROS 2 recording), which
  keep bounded state.

Each has the writers' interface (`write(rows, strings)`, `close()`); see
`qauv.cosim.engine.result_writers`. An observer is made by a factory that
Master.run calls with the run's `RunColumns` before the first row.
"""
from __future__ import annotations

from collections import namedtuple
from typing import TYPE_CHECKING, Protocol

import numpy as np

from qauv.errors import ConfigurationError

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Sequence

    from numpy.typing import NDArray

#: What an observer factory is given: the columns' names and units, their csv_sink letters (`kinds`: "r" for a
#: Real, ...) and run.json's content before the run (`info`).
RunColumns = namedtuple("RunColumns", "names units kinds info")


class RowWriter(Protocol):
    """The writers' interface: write(rows, strings) takes a (rows, width) float64 block and its String cells (row
    by row), close() ends the rows."""

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None: ...

    def close(self) -> None: ...


def rows_per_output(output_interval: float, step: float) -> int:
    """The number of communication steps per row of result.csv for an output interval (s).

    Parameters
    ----------
    output_interval : float
        The time between two rows of result.csv (s): a positive whole multiple of `step`.
    step : float
        The communication step (s).

    Returns
    -------
    int
        n >= 1 with n * step = output_interval (to 1e-9 relative).

    Raises
    ------
    qauv.errors.ConfigurationError
        Not a positive whole multiple of the step.
    """
    n = round(output_interval / step) if output_interval > 0 and np.isfinite(output_interval) else 0
    if n < 1 or abs(n * step - output_interval) > 1e-9 * output_interval:
        raise ConfigurationError(f"output interval = {output_interval!r} s: expected a positive whole multiple of "
                                 f"the communication step {step!r} s")
    return n


class EveryNth:
    """Passes communication points 0, n, 2n, ... of the rows it gets to `writer`, and the last one at close().

    Rows are numbered in the order they come (row 0: the start time); the last
    row (the stop time, an FMU's end, or the last completed point of a failed
    run) is written at close() unless it was on the grid already.
    """

    def __init__(self, writer: RowWriter, n: int) -> None:
        self.writer, self.n = writer, n
        self.seen = 0  # rows received so far
        # (row, its String cells) of the last row received, when not written
        self.held: tuple[NDArray[np.float64], list[str]] | None = None

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        """Take a (rows, width) block and its String cells (row by row); pass on the rows on the grid."""
        count = len(rows)
        if count == 0:
            return
        per_row = len(strings) // count
        picked = np.flatnonzero((self.seen + np.arange(count)) % self.n == 0)
        if picked.size:
            cells = [c for i in picked.tolist() for c in strings[i * per_row:(i + 1) * per_row]]
            self.writer.write(rows[picked], cells)
        self.seen += count
        last = count - 1
        self.held = None if picked.size and picked[-1] == last else (
            rows[last:].copy(), list(strings[last * per_row:]))

    def close(self) -> None:
        """Write the last row if it is off the grid, then close the writer."""
        try:
            if self.held is not None:
                self.writer.write(*self.held)
                self.held = None
        finally:
            self.writer.close()


class Progress:
    """An observer that tells progress(fraction) how far the run is after each block of rows: the share of the
    plan's n_steps communication steps done (0 at the initial row, 1 at the stop time), as a progress bar wants it."""

    def __init__(self, progress: Callable[[float], object], n_steps: int) -> None:
        self.progress, self.n_steps, self.seen = progress, n_steps, 0

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        self.seen += len(rows)
        self.progress((self.seen - 1) / self.n_steps)

    def close(self) -> None:
        """Nothing to release."""


class Observed:
    """Hands every block to `writer` and to each observer (objects with write(rows, strings) and close()).

    An observer's failure at close does not leave the others or the run's
    file open: close() closes every observer and the writer, then raises the
    first error.
    """

    def __init__(self, writer: RowWriter, observers: Iterable[RowWriter]) -> None:
        self.writer, self.observers = writer, list(observers)

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        self.writer.write(rows, strings)
        for observer in self.observers:
            observer.write(rows, strings)

    def close(self) -> None:
        errors = []
        for closing in [*self.observers, self.writer]:
            try:
                closing.close()
            except Exception as error:  # each is closed; the first error is the one raised
                errors.append(error)
        if errors:
            raise errors[0]

