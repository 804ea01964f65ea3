"""The figures' decimated data (qauv.studies.figures.data) against the full data: the same drawing per pixel column.

A drawing is compared numerically: for each pixel column of each panel, the
lowest and highest point that the lines pass through there (their vertices in
the column and where they cross its edges), in pixels. A bucket of rows may
straddle two pixel columns (it spans about a quarter of one), so that its
extreme is drawn in the neighbouring column: every extreme of the full drawing
must be in the decimated drawing in its column or a neighbour, and the
decimated drawing may have no extreme that the full one does not have there.
"""
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from qauv.cosim.engine.results import MissingColumn, Result
from qauv.cosim.engine.row_sinks import RunColumns
from qauv.studies.figures import plots
from qauv.studies.figures.data import FigureData, run_figure_data
from qauv.studies.figures.series import RUN_KEYS, function

VELOCITIES = [f"plant.{n}" for n, _ in plots._VELOCITIES]


def synthetic(n_rows, seed=0, step=0.01):
    """A Result of the velocity columns: slow waves, noise, and one-row spikes that a thinning would lose."""
    rng = np.random.default_rng(seed)
    t = step * np.arange(n_rows)
    columns = [t]
    for k in range(len(VELOCITIES)):
        y = np.sin(2 * np.pi * t / (50 + 30 * k)) + 0.05 * rng.standard_normal(n_rows)
        spikes = rng.choice(n_rows, 8, replace=False)
        y[spikes] += rng.choice([-3.0, 3.0], 8)
        columns.append(y)
    names = ["time"] + VELOCITIES
    return Result(names, ["s"] + ["m/s"] * len(VELOCITIES), np.column_stack(columns))


def decimated(result, chunk=1000, buckets=2048):
    """The FigureData of `result`, fed in blocks of `chunk` rows as the master hands them."""
    data = FigureData(result.names, result.units, "r" * len(result.names), len(result.data),
                      {key: function(key) for key in VELOCITIES}, buckets=buckets)
    for start in range(0, len(result.data), chunk):
        data.write(result.data[start:start + chunk])
    data.close()
    return data


def column_extremes(ax):
    """{line index: (lowest, highest) y in pixels per pixel column} of the lines of `ax`."""
    x_lo, x_hi = ax.transData.transform([(ax.get_xlim()[0], 0), (ax.get_xlim()[1], 0)])[:, 0]
    columns = np.arange(int(np.floor(x_lo)), int(np.ceil(x_hi)))
    extremes = []
    for line in ax.get_lines():
        xy = ax.transData.transform(np.column_stack([line.get_xdata(), line.get_ydata()]))
        x, y = xy[:, 0], xy[:, 1]
        edges = np.interp(columns, x, y, left=np.nan, right=np.nan)  # the line where it crosses each column's edge
        low, high = edges.copy(), edges.copy()
        low[:-1], high[:-1] = np.fmin(edges[:-1], edges[1:]), np.fmax(edges[:-1], edges[1:])
        at = np.searchsorted(columns, x, side="right") - 1
        inside = (at >= 0) & (at < len(columns))
        np.fmin.at(low, at[inside], y[inside])
        np.fmax.at(high, at[inside], y[inside])
        extremes.append((low, high))
    return extremes


def neighbourhood(values, reduce):
    """reduce (np.fmax or np.fmin) of each pixel column's value and its two neighbours'."""
    padded = np.concatenate([[np.nan], values, [np.nan]])
    return reduce(reduce(padded[:-2], padded[1:-1]), padded[2:])


def lost_or_invented(full, other):
    """The largest gap (pixels) between the extremes per column of `full` and `other`, neighbours allowed."""
    gaps = []
    for (low_a, high_a), (low_b, high_b) in zip(full, other):
        gaps += [high_a - neighbourhood(high_b, np.fmax), neighbourhood(low_b, np.fmin) - low_a,
                 high_b - neighbourhood(high_a, np.fmax), neighbourhood(low_a, np.fmin) - low_b]
    return max(np.nanmax(g) for g in gaps)


def drawn(result):
    fig, axes = plots._time_panels([("run", result)], [(name, name) for name in VELOCITIES], None, ncols=2)
    FigureCanvasAgg(fig).draw()
    return fig, axes


def test_decimated_drawing_has_the_full_drawings_extremes_in_every_pixel_column():
    full = synthetic(20001)
    data = decimated(full)
    t, y = data.xy(VELOCITIES[0])
    assert len(t) < len(full.data) / 4  # it is decimated
    _, full_axes = drawn(full)
    _, decimated_axes = drawn(data)
    for a, b in zip(full_axes, decimated_axes):
        assert a.get_xlim() == b.get_xlim() and a.get_ylim() == b.get_ylim()  # the same data limits
        full_extremes, decimated_extremes = column_extremes(a), column_extremes(b)
        assert all(np.array_equal(np.isnan(x[0]), np.isnan(y[0])) for x, y in zip(full_extremes, decimated_extremes))
        assert lost_or_invented(full_extremes, decimated_extremes) <= 1e-6


def test_thinning_instead_would_lose_the_spikes():
    """The comparison above can fail: every 30th row (as many points) misses the one-row spikes by many pixels."""
    full = synthetic(20001)
    thinned = Result(full.names, full.units, full.data[::30])
    _, full_axes = drawn(full)
    _, thinned_axes = drawn(thinned)
    worst = max(lost_or_invented(column_extremes(a), column_extremes(b)) for a, b in zip(full_axes, thinned_axes))
    assert worst > 10


def test_a_short_run_keeps_every_row():
    full = synthetic(3001)
    t, y = decimated(full).xy("plant.u")
    assert np.array_equal(t, full.time) and np.array_equal(y, full["plant.u"])


@pytest.mark.parametrize("chunk", [1, 7, 1000, 60001])
def test_blocks_of_any_size_give_the_same_points(chunk):
    full = synthetic(20001, seed=3)
    reference = decimated(full, chunk=60001, buckets=512).xy("plant.q")
    points = decimated(full, chunk=chunk, buckets=512).xy("plant.q")
    assert all(np.array_equal(a, b) for a, b in zip(points, reference))
    assert points[1].max() == full["plant.q"].max() and points[1].min() == full["plant.q"].min()


def test_an_unwrapped_angle_continues_across_blocks():
    t = 0.01 * np.arange(5000)
    angle = 0.004 * np.arange(5000)  # turns through several multiples of 2 pi
    names = ["time", "ocean.current_north", "ocean.current_east"]
    full = Result(names, ["s", "m/s", "m/s"], np.column_stack([t, np.cos(angle), np.sin(angle)]))
    data = FigureData(names, full.units, "rrr", len(t), {"current direction": function("current direction")},
                      unwrapped=("current direction",))
    for start in range(0, len(t), 1000):
        data.write(full.data[start:start + 1000])
    data.close()
    t_kept, y = data.xy("current direction")
    np.testing.assert_allclose(y, 0.4 * t_kept, atol=1e-9)
    assert y[-1] > 6 * np.pi


def test_run_keys_are_drawable_from_a_run(tmp_path):
    """Every series qauv run draws exists for the default system's columns; missing ones are left out."""
    names = ["time", "plant.u"]
    data = run_figure_data(10)(RunColumns(names, ["s", "m/s"], "rr", {}))
    data.write(np.array([[0.0, 1.0], [0.01, 2.0]]))
    data.close()
    assert data.xy("plant.u")[1].tolist() == [1.0, 2.0]
    with pytest.raises(MissingColumn, match="plant.v"):
        data.xy("plant.v")
    assert len(RUN_KEYS) == len(set(RUN_KEYS))
