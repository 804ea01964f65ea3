"""The data of `qauv run`'s figures, decimated as the run goes: min and max per bucket, so that no peak is lost.

A figure of a time series is at most a few hundred pixels wide, so that a run
of 60,000 or 8.6 million rows draws many rows into each pixel column. What the
drawing shows of a pixel column is the extremes of its rows (and the lines
joining its neighbours). `FigureData` sees every row of the run (an observer
of `qauv.cosim.engine.row_sinks.Observed`) and keeps, per series drawn and per
bucket of consecutive rows, the two rows where the series is smallest and
largest, in time order: BUCKETS buckets over the planned run, several per
pixel column of the widest panel, so that the drawn extremes of every pixel
column are those of the full data (tests/test_figure_data.py compares the two
drawings column by column). A run of at most 2 BUCKETS rows keeps every row,
and its figures are those of the full data. The 3-D path is kept as every
bucket's first row. Memory: a few MB, whatever the run's length.

The series (qauv.studies.figure_series) are computed on every block of rows
as the figures compute them on a whole result; an angle unwrapped over the
run is continued across blocks (np.unwrap).
"""
import math

import numpy as np

from qauv.cosim.engine.results import Result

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

    def __init__(self, names, units, kinds, n_rows, series, path_columns=(), unwrapped=(), buckets=BUCKETS):
        self.names, self.units = list(names), list(units)
        self.functions = dict(series)
        self.size = max(1, math.ceil(n_rows / buckets)) if n_rows > 2 * buckets else 1
        self.path_columns = [c for c in path_columns if c in self.names]
        self.unwrapped = set(unwrapped)
        self.seen = 0
        self.pending = {}  # key -> values of the rows of the bucket not yet complete
        self.pending_time = np.zeros(0)
        self.points = {}  # key -> list of (t, y) arrays
        self.path_rows = []
        self.last = {}  # key -> the last value of an unwrapped series
        self.ends = {}  # key -> [(t, y) of the first row, (t, y) of the last row so far]: the data limits

    def __getstate__(self):
        """What a pickle carries (to the figure worker): the decimated points, not the series' functions."""
        return {**self.__dict__, "functions": {}, "pending": {}}

    def __contains__(self, name):
        return name in self.names

    def write(self, rows, strings=()):
        """Take a (rows, width) block of the run (every row of it, in order)."""
        if len(rows) == 0:
            return
        block = Result(self.names, self.units, np.asarray(rows))
        first = self.seen
        self.seen += len(rows)
        if self.path_columns:
            at = np.flatnonzero((first + np.arange(len(rows))) % self.size == 0)
            self.path_rows.append(np.column_stack([block[c][at] for c in self.path_columns]))
        time = np.concatenate([self.pending_time, block.time])
        complete = (self.seen // self.size) * self.size - (first - len(self.pending_time))
        for key in list(self.functions):
            try:
                values = np.asarray(self.functions[key](block), dtype=float)
            except KeyError:  # a column the series needs is not in the result: no such series
                del self.functions[key]
                continue
            if key in self.unwrapped:
                values = np.unwrap(np.concatenate([self.last.get(key, values[:1]), values]))[1:]
                self.last[key] = values[-1:]
            self.ends.setdefault(key, [(block.time[:1], values[:1])])[1:] = [(block.time[-1:], values[-1:])]
            values = np.concatenate([self.pending.get(key, np.zeros(0)), values])
            self._reduce(key, time[:complete], values[:complete])
            self.pending[key] = values[complete:]
        self.pending_time = time[complete:]

    def _reduce(self, key, time, values):
        """Keep the (t, y) of each whole bucket's min and max, in time order (every row when buckets are 1 row)."""
        if not len(values):
            return
        if self.size == 1:
            self.points.setdefault(key, []).append((time, values))
            return
        buckets = values.reshape(-1, self.size)
        start = np.arange(len(buckets))[:, None] * self.size
        low, high = buckets.argmin(axis=1)[:, None], buckets.argmax(axis=1)[:, None]
        picked = start + np.sort(np.hstack([low, high]), axis=1)
        keep = np.ones(picked.shape, bool)
        keep[:, 1] = picked[:, 0] != picked[:, 1]  # a constant bucket: one point
        picked = picked[keep]
        self.points.setdefault(key, []).append((time[picked], values[picked]))

    def close(self):
        """Reduce the last, partial bucket."""
        if len(self.pending_time):
            size, self.size = self.size, len(self.pending_time)
            for key, values in self.pending.items():
                if key in self.functions:
                    self._reduce(key, self.pending_time, values)
            self.size = size
            self.pending, self.pending_time = {}, np.zeros(0)

    def xy(self, key):
        """(t, y) of series `key` (a column name or a key of `series`) to draw; KeyError when there is none."""
        if key not in self.points:
            raise KeyError(f"no column {key!r} in the result (columns: {', '.join(self.names)})")
        (t0, y0), (t1, y1) = self.ends[key]
        t, y = (np.concatenate(v) for v in zip(*self.points[key]))
        head, tail = int(t0[0] < t[0]), int(t1[0] > t[-1])  # the first and last rows, where no bucket kept them
        return (np.concatenate([t0[:head], t, t1[:tail]]), np.concatenate([y0[:head], y, y1[:tail]]))

    def path(self):
        """{column: values} of the 3-D path's columns, every bucket's first row."""
        rows = np.vstack(self.path_rows) if self.path_rows else np.zeros((0, len(self.path_columns)))
        return {c: rows[:, j] for j, c in enumerate(self.path_columns)}

    def __getitem__(self, name):
        """The path column `name` (what plots.path_figure reads), else KeyError."""
        path = self.path()
        if name not in path:
            raise KeyError(f"no column {name!r} in the result (columns: {', '.join(self.names)})")
        return path[name]


def run_figure_data(n_rows):
    """A factory f(names, units, kinds) -> the FigureData of `qauv run`'s figures (figure_series.RUN_KEYS),
    for Master.run(..., observers=[...]) of a run planned to `n_rows` rows."""
    from qauv.studies.figure_series import PATH, RUN_KEYS, UNWRAPPED, function

    return lambda names, units, kinds: FigureData(names, units, kinds, n_rows,
                                                  {key: function(key) for key in RUN_KEYS}, PATH, UNWRAPPED)
