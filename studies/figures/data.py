"""The data of `qauv run`'s figures, decimated as the run goes: min and max per bucket, so that no peak is lost.

A figure of a time series is at most a few hundred pixels wide, so that a run
of 60,000 or 8.6 million rows draws many rows into each pixel column. What the
drawing shows of a pixel column is the extremes of its rows (and the lines
joining its neighbours). `FigureData` sees every row of the run (an observer
of `qauv.cosim.engine.row_sinks.Observed`) and keeps, per series drawn and per
bucket of consecutive rows, the two rows where the series is smallest and
largest, in time order: BUCKETS buckets over the planned run, several per
pixel column of the widest panel, so that the drawn extremes of every pixel
column are those of the full data (tests/studies/test_figure_data.py compares the two
drawings column by column). A run of at most 2 BUCKETS rows keeps every row,
and its figures are those of the full data. The 3-D path is kept as every
bucket's first row. Memory: a few MB, whatever the run's length.

The series (qauv.studies.figures.series) are computed on every block of rows
as the figures compute them on a whole result; an angle unwrapped over the
run is continued across blocks (np.unwrap).
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from qauv.cosim.engine.results import MissingColumn, Result
from qauv.studies.figures.series import PATH, RUN_KEYS, UNWRAPPED, function

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping, Sequence

    from numpy.typing import NDArray

    from qauv.cosim.engine.row_sinks import RunColumns

#: Buckets over a run (about four per pixel column of a 6-inch panel at 110 dpi).
BUCKETS = 2048


class FigureData:
    """Decimated series of a run, filled block by block; `xy(key)` gives (t, y) to draw, `path()` the 3-D path.

    Parameters
    ----------
    names, units, kinds : sequence
        The result's columns, as the master's writers get them.
    n_rows : int
        The rows the run is planned to have (its communication points).
    series : dict
        {key: function of a Result -> one value per row} of the series to keep (a series whose columns the
        result lacks is left out).
    path_columns : sequence of str
        The columns of the 3-D path (kept as every bucket's first row).
    unwrapped : collection of str
        Keys whose values are angles unwrapped over the run.
    buckets : int
        Buckets over the run.
    """

    def __init__(self, names: Iterable[str], units: Iterable[str], kinds: Iterable[str], n_rows: int,
                 series: Mapping[str, Callable[[Result], NDArray[np.float64]]], path_columns: Iterable[str] = (),
                 unwrapped: Iterable[str] = (), buckets: int = BUCKETS) -> None:
        self.names, self.units = list(names), list(units)
        self.functions = dict(series)
        self.size = max(1, math.ceil(n_rows / buckets)) if n_rows > 2 * buckets else 1
        self.path_columns = [c for c in path_columns if c in self.names]
        self.unwrapped = set(unwrapped)
        # the series kept, in the order of the columns of `pending` (set by the first block)
        self.keys: list[str] | None = None
        self.seen = 0
        # the bucket in progress: (4, keys) t and y of its min, t and y of its max per series
        self.pending: NDArray[np.float64] | None = None
        # per reduced part: (times, values), each (points, keys)
        self.kept: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        self.path_rows: list[NDArray[np.float64]] = []
        # the first and the last row of (time, series): the data limits
        self.first: NDArray[np.float64] | None = None
        self.last: NDArray[np.float64] | None = None

    def __getstate__(self) -> dict[str, object]:
        """What a pickle carries (to the figure worker): the decimated points, not the series' functions."""
        return {**self.__dict__, "functions": {}}

    def __contains__(self, name: str) -> bool:
        return name in self.names

    def write(self, rows: NDArray[np.float64], strings: Sequence[str] = ()) -> None:
        """Take a (rows, width) block of the run (every row of it, in order)."""
        if len(rows) == 0:
            return
        rows = np.asarray(rows)
        block = Result(self.names, self.units, rows)
        first = self.seen
        self.seen += len(rows)
        if self.path_columns:
            at = np.flatnonzero((first + np.arange(len(rows))) % self.size == 0)
            self.path_rows.append(rows[at][:, [self.names.index(c) for c in self.path_columns]])
        values = self._series(block)
        if self.first is None:
            self.first = values[:1]
        self.last = values[-1:]
        head = min(len(values), (-first) % self.size)  # the rows that complete the bucket begun before
        if head:
            self._extend(values[:head], complete=(first + head) % self.size == 0)
        whole = (len(values) - head) // self.size * self.size
        self._reduce(values[head:head + whole], self.size)
        if head + whole < len(values):
            self._extend(values[head + whole:], complete=False)

    def _extend(self, values: NDArray[np.float64], complete: bool) -> None:
        """Merge rows into the bucket in progress (`pending`: its min and max rows per series); keep it if complete."""
        t, series = values[:, :1], values[:, 1:]
        keys = np.arange(series.shape[1])
        low, high = series.argmin(axis=0), series.argmax(axis=0)
        part = np.stack([t[low, 0], series[low, keys], t[high, 0], series[high, keys]])  # (4, keys)
        if self.pending is not None:
            earlier = self.pending
            lower, higher = earlier[1] <= part[1], earlier[3] >= part[3]  # ties: the earlier row, as argmin does
            part[:2] = np.where(lower, earlier[:2], part[:2])
            part[2:] = np.where(higher, earlier[2:], part[2:])
        self.pending = part
        if complete:
            self._keep_pending()

    def _keep_pending(self) -> None:
        """Keep the bucket in progress: its min and max per series, in time order (one point when the same row)."""
        assert self.pending is not None  # called only with a bucket in progress
        t_low, y_low, t_high, y_high = self.pending
        swap = t_high < t_low
        t = np.stack([np.where(swap, t_high, t_low), np.where(swap, t_low, t_high)])
        y = np.stack([np.where(swap, y_high, y_low), np.where(swap, y_low, y_high)])
        once = t[0] == t[1]
        t[1][once], y[1][once] = np.nan, np.nan
        self.kept.append((t, y))
        self.pending = None

    def _series(self, block: Result) -> NDArray[np.float64]:
        """(rows, 1 + keys) of the block: its time, then each series (the angles unwrapped from the last block)."""
        if self.keys is None:
            self.keys = [key for key in self.functions if key in self.names or self._has(key, block)]
            self.columns = [0] + [self.names.index(k) if k in self.names else -1 for k in self.keys]
        values = block.data[:, self.columns]
        for j, key in enumerate(self.keys, start=1):
            if self.columns[j] < 0:
                values[:, j] = self.functions[key](block)
            if key in self.unwrapped:
                previous = values[:1, j] if self.last is None else self.last[0, j:j + 1]
                values[:, j] = np.unwrap(np.concatenate([previous, values[:, j]]))[1:]
        return values

    def _has(self, key: str, block: Result) -> bool:
        try:
            self.functions[key](block)
        except MissingColumn:  # a column the series needs is not in the result: no such series
            return False
        return True

    def _reduce(self, values: NDArray[np.float64], size: int) -> None:
        """Keep the (t, y) of each whole bucket's min and max per series, in time order (size 1: every row)."""
        if not len(values) or not self.keys:  # no rows, or a system with none of the figures' series
            return
        if size == 1:
            times = np.repeat(values[:, :1], len(self.keys), axis=1)
            self.kept.append((times, values[:, 1:]))
            return
        buckets = values.reshape(-1, size, values.shape[1])
        n, keys = len(buckets), len(self.keys)
        series = np.ascontiguousarray(buckets[:, :, 1:].transpose(0, 2, 1))  # (buckets, keys, rows): rows contiguous
        low, high = series.argmin(axis=2), series.argmax(axis=2)  # (buckets, keys)
        picked = np.stack([np.minimum(low, high), np.maximum(low, high)], axis=1)  # (buckets, 2, keys), in order
        y = np.take_along_axis(series, picked.transpose(0, 2, 1), axis=2).transpose(0, 2, 1)
        t = np.take_along_axis(buckets[:, :, 0], picked.reshape(n, 2 * keys), axis=1).reshape(n, 2, keys)
        once = picked[:, 0] == picked[:, 1]  # a bucket whose min and max are one row: that point once
        t[:, 1][once], y[:, 1][once] = np.nan, np.nan
        self.kept.append((t.reshape(-1, keys), y.reshape(-1, keys)))

    def close(self) -> None:
        """Keep the last, partial bucket."""
        if self.pending is not None:
            self._keep_pending()

    def xy(self, key: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(t, y) of series `key` (a column name or a key of `series`) to draw; MissingColumn when there is none."""
        # (keys, first and last are set by the first block, before anything is kept)
        if not self.kept or self.keys is None or key not in self.keys:
            raise MissingColumn(f"no column {key!r} in the result (columns: {', '.join(self.names)})")
        j = self.keys.index(key)
        t = np.concatenate([part[0][:, j] for part in self.kept])
        y = np.concatenate([part[1][:, j] for part in self.kept])
        drawn = ~np.isnan(t)
        t, y = t[drawn], y[drawn]
        assert self.first is not None and self.last is not None  # set with the first block (see above)
        (t0, y0), (t1, y1) = (self.first[0, [0, j + 1]], self.last[0, [0, j + 1]])
        head, tail = int(t0 < t[0]), int(t1 > t[-1])  # the first and last rows, where no bucket kept them
        return np.concatenate([[t0] * head, t, [t1] * tail]), np.concatenate([[y0] * head, y, [y1] * tail])

    def path(self) -> dict[str, NDArray[np.float64]]:
        """{column: values} of the 3-D path's columns, every bucket's first row."""
        rows = np.vstack(self.path_rows) if self.path_rows else np.zeros((0, len(self.path_columns)))
        return {c: rows[:, j] for j, c in enumerate(self.path_columns)}

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """The path column `name` (what plots.path_figure reads), else MissingColumn."""
        path = self.path()
        if name not in path:
            raise MissingColumn(f"no column {name!r} in the result (columns: {', '.join(self.names)})")
        return path[name]


def xy(result: Result | FigureData, key: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(t, y) of series `key` (qauv.studies.figures.series.function) of a whole Result, or of decimated data."""
    if isinstance(result, FigureData):
        return result.xy(key)
    return result.time, function(key)(result)


def run_figure_data(n_rows: int) -> Callable[[RunColumns], FigureData]:
    """A factory f(columns) -> the FigureData of `qauv run`'s figures (figure_series.RUN_KEYS), for
    Master.run(..., observers=[...]) of a run planned to `n_rows` rows (columns: row_sinks.RunColumns)."""
    return lambda columns: FigureData(columns.names, columns.units, columns.kinds, n_rows,
                                      {key: function(key) for key in RUN_KEYS}, PATH, UNWRAPPED)
