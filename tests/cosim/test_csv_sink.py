"""result.csv's number formatting: exact round trip, the shortest digits (those of repr), NaN and infinities; the
sink's input read ahead of the formatting."""
import math
import os
import re
import struct

import numpy as np
import pytest

from qauv.cosim.engine.csv_sink import ReadAhead, format_rows


def significand_digits(text):
    """The significant digits of a number written in decimal, without sign, point, exponent or leading zeros."""
    mantissa = re.split("[eE]", text.lstrip("-"))[0].replace(".", "")
    return mantissa.lstrip("0").rstrip("0") or "0"


@pytest.fixture(scope="module")
def doubles():
    """Doubles of every magnitude: random bit patterns (finite ones), powers of ten, and edge values."""
    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2**64, size=20000, dtype=np.uint64)
    random = bits.view(np.float64)
    edges = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 0.1, 1 / 3, 1e-7,
             2.5e-5, 1e16, 1e21, 1e22, 123456789012345680.0, math.pi, 100.0]
    values = np.concatenate([random[np.isfinite(random)], 10.0 ** np.arange(-320, 309), edges])
    return values[: len(values) // 7 * 7].reshape(-1, 7)


def test_every_number_reads_back_exactly(doubles):
    lines = format_rows(doubles).decode().splitlines()
    assert len(lines) == len(doubles)
    back = np.array([[float(v) for v in line.split(",")] for line in lines])
    assert np.array_equal(back.view(np.uint64), doubles.view(np.uint64))  # bit for bit, -0.0 included


def test_digits_are_the_shortest_ones_repr_gives(doubles):
    written = format_rows(doubles).decode().replace("\n", ",").rstrip(",").split(",")
    assert [significand_digits(w) for w in written] == [significand_digits(repr(v)) for v in doubles.ravel().tolist()]


def test_rows_with_nan_or_infinity_are_written_with_repr():
    rows = np.array([[1.0, 2.5], [math.nan, -math.inf], [math.inf, 0.1]])
    assert format_rows(rows) == b"1.0,2.5\nnan,-inf\ninf,0.1\n"


def test_one_column_and_one_row():
    assert format_rows(np.array([[0.5], [-2.0]])) == b"0.5\n-2.0\n"
    assert format_rows(np.array([[0.1, 3.0]])) == b"0.1,3.0\n"


def test_mixed_kinds_read_back_by_pandas_as_what_was_written():
    """Reals exact, Integers as integers, Booleans 0/1, Strings quoted (commas, quotes, newlines inside)."""
    import io

    import pandas as pd

    from qauv.cosim.engine.csv_sink import format_block

    kinds = "ribssr"  # String columns hold placeholders in the float64 rows
    rows = np.array([[0.1, -2147483648.0, 1.0, 0.0, 0.0, math.nan], [1 / 3, 2147483647.0, 0.0, 0.0, 0.0, math.inf]])
    strings = ['a,"b"', "", "x\ny", "plain"]  # row by row
    text = format_block(rows, kinds, strings).decode()
    assert text.splitlines()[0].split(",")[:3] == ["0.1", "-2147483648", "1"]
    back = pd.read_csv(io.StringIO("r,i,b,s1,s2,r2\n" + text), keep_default_na=False)
    assert back["r"].tolist() == [0.1, 1 / 3] and back["i"].tolist() == [-2147483648, 2147483647]
    assert back["b"].tolist() == [1, 0]
    assert back["s1"].tolist() == ['a,"b"', "x\ny"] and back["s2"].tolist() == ["", "plain"]
    assert text.splitlines()[0].endswith(",nan") and ",inf" in text


def _pipe_holds(fd):
    """Bytes waiting in the pipe whose read end is fd (FIONREAD)."""
    import fcntl
    import termios

    return struct.unpack("i", fcntl.ioctl(fd, termios.FIONREAD, b"\0\0\0\0"))[0]


def test_the_sink_input_empties_the_pipe_at_each_read_and_keeps_the_bytes_in_order():
    """ReadAhead takes what has arrived before handing out n bytes (so the writer of the pipe never waits on a
    block being formatted), at most `most` bytes held, and returns the input exactly, in order, to its end."""
    data = np.random.default_rng(3).integers(0, 256, 50_000, dtype=np.uint8).tobytes()
    r, w = os.pipe()
    try:
        os.write(w, data)
        source = ReadAhead(r, most=20_000)
        first = source.read(100)
        assert first == data[:100]
        assert len(source.held) == 20_000 - 100 and _pipe_holds(r) == len(data) - 20_000  # read ahead to `most`
        source.most = 1 << 20
        second = source.read(7)
        assert _pipe_holds(r) == 0 and len(source.held) == len(data) - 107  # what had arrived, taken
        os.close(w)
        w = -1
        rest = b""
        while chunk := source.read(4_096):
            rest += chunk
        assert first + second + rest == data and source.ended
    finally:
        os.close(r)
        if w >= 0:
            os.close(w)
