"""The writer process of `qauv.cosim.engine.result_writers.ResultWriter`: row blocks on stdin -> CSV rows appended
to a file.

`main(PATH, KINDS)` runs as a writer process (result_writers.SinkProcess). KINDS has one letter per
column: r (Real), i (Integer, Enumeration), l and u (an FMI 3.0 Int64 or
UInt64: the float64 cell holds the value's 64 bits, so that no value is
rounded), b (Boolean: 0 or 1), s (String, always quoted). Each block is a frame: the number of rows and of String bytes
(two little-endian uint64), the rows as float64 (String columns as
placeholders), then the String cells of the block, row by row, separated by
NUL. Each block is written and flushed before the next is read; end of input
ends the process. A write that fails (a full disk or quota, a file past its
size limit) keeps the complete rows that fitted (the file is cut after the
last whole line) and ends the process with one line on stderr naming the
file, the reason and the rows on disk, exit code FULL_EXIT.

Reals are written in their shortest round-trip form: the digits of Python's
repr, formatted by orjson's compiled shortest-digits (Ryu) formatter, about
twenty times faster than repr. The notation may differ from repr's
(1e-7 for 1e-07, 0.000025 for 2.5e-05); every number reads back to the exact
double. NaN and infinities, which orjson cannot write, are written with repr
(nan, inf, -inf). Integers are written as integers, also through orjson.
"""
from __future__ import annotations

import os
import select
import struct
import sys
from typing import TYPE_CHECKING

import numpy as np
import orjson

if TYPE_CHECKING:
    from collections.abc import Sequence
    from io import FileIO

    from numpy.typing import NDArray

FRAME = struct.Struct("<QQ")
#: How a sink process tells its parent that its file did not take a block: the parent (ResultWriter, the MCAP
#: sink) then raises qauv.errors.OutputError, whose exit code the command exits with. A signal between two
#: processes, not one of qauv's exit codes.
FULL_EXIT = 4
#: Column letters whose float64 cells are the bits of an integer of this type.
_BITS = {"l": np.int64, "u": np.uint64}


#: bytes.translate table of format_rows: each row's ']' becomes its line's end ('[' is deleted).
_ROW_ENDS = bytes.maketrans(b"]", b"\n")


#: The most bytes of input a sink process holds beyond the block it is writing (ReadAhead): a bound on its memory.
READ_AHEAD = 64 << 20


class ReadAhead:
    """A sink process's input, file descriptor `fd`, read ahead of its formatting: each `read` first takes what has
    arrived, until `most` bytes are held (READ_AHEAD), so that the pipe (1 MiB: two or three blocks of the
    default mission) is emptied between two blocks and the master's writes do not wait for the formatting of the
    blocks before theirs."""

    def __init__(self, fd: int, most: int = READ_AHEAD) -> None:
        self.fd, self.most, self.held, self.ended = fd, most, bytearray(), False
        self.poll = select.poll()
        self.poll.register(fd, select.POLLIN)

    def read(self, n: int) -> bytes:
        """The next n bytes (fewer only at the end of the input)."""
        while not self.ended and len(self.held) < self.most and self.poll.poll(0):
            self._take(self.most - len(self.held))
        while not self.ended and len(self.held) < n:
            self._take(n - len(self.held))
        data = bytes(self.held[:n])
        del self.held[:n]  # a bytearray drops its front without moving the rest
        return data

    def _take(self, most: int) -> None:
        data = os.read(self.fd, most)
        self.ended = not data
        self.held += data


def format_rows(rows: NDArray[np.float64]) -> bytes | bytearray:
    """CSV text (a bytearray, one line per row, comma-separated) of a (rows, width) float64 array of Reals.

    orjson writes the block as [[a,b],[c,d]]: the comma after each row's ']' and the outer ']' are
    turned into '[', then one translate makes every ']' a newline and drops every '['.
    """
    text = bytearray(orjson.dumps(rows, option=orjson.OPT_SERIALIZE_NUMPY))
    chars = np.frombuffer(text, dtype=np.uint8)
    row_ends = np.flatnonzero(chars == ord("]"))[:-1]  # the last ']' is the outer one, just after the last row's
    chars[row_ends + 1] = ord("[")
    text = text.translate(_ROW_ENDS, b"[")
    finite = np.isfinite(rows).all(axis=1)
    if finite.all():
        return text
    lines = text.splitlines(keepends=True)  # orjson wrote NaN and infinities as null: these rows through repr
    for i in np.flatnonzero(~finite):
        lines[i] = (",".join(map(repr, rows[i].tolist())) + "\n").encode()  # pyright: ignore[reportCallIssue, reportArgumentType] (bytes among the bytearrays: join takes both)
    return b"".join(lines)


def _cells(column: NDArray[np.float64], kind: str) -> list[bytes]:
    """The CSV cells (bytes) of one float64 column of kind r, i, l, u or b."""
    column = np.ascontiguousarray(column)
    if kind == "r":
        cells = orjson.dumps(column, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1].split(b",")
        for i in np.flatnonzero(~np.isfinite(column)):
            cells[i] = repr(float(column[i])).encode()
        return cells
    if kind in _BITS:
        values = column.view(_BITS[kind])
    else:
        values = ((column != 0) if kind == "b" else column).astype(np.int64)
    return orjson.dumps(values, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1].split(b",")


def _quoted(cell: str) -> bytes:
    return b'"' + cell.replace('"', '""').encode("utf-8") + b'"'


def format_block(rows: NDArray[np.float64], kinds: str, strings: Sequence[str] = ()) -> bytes | bytearray:
    """CSV text (bytes) of a (rows, width) float64 block whose columns are of `kinds`.

    Parameters
    ----------
    rows : numpy.ndarray
        (rows, len(kinds)) float64; Integer and Boolean columns hold their values, l and u columns their bits,
        String columns anything.
    kinds : str
        One letter per column: r, i, l, u, b or s (see the module docstring).
    strings : sequence of str
        The String cells, row by row (all String columns of row 0, then of row 1, ...).

    Returns
    -------
    bytes
        One line per row, comma-separated, each ending in a newline.
    """
    if len(rows) == 0:
        return b""
    if set(kinds) == {"r"}:
        return format_rows(rows)
    n_strings = kinds.count("s")
    columns = []
    for j, kind in enumerate(kinds):
        if kind == "s":
            k = kinds[:j].count("s")
            columns.append([_quoted(cell) for cell in strings[k::n_strings]])
        else:
            columns.append(_cells(rows[:, j], kind))
    return b"".join([b",".join(line) + b"\n" for line in zip(*columns)])


def append_lines(out: FileIO, data: bytes | bytearray) -> int:
    """Write `data` (whole lines) at the end of the unbuffered file `out`; the number of lines on disk after it.

    On an OSError the file is cut after the last whole line that was written, then the error is raised
    with the count of lines of `data` kept as its `lines`.
    """
    start, done = os.fstat(out.fileno()).st_size, 0
    try:
        while done < len(data):
            done += out.write(memoryview(data)[done:])
    except OSError as error:
        kept = data.rfind(b"\n", 0, done) + 1
        out.truncate(start + kept)
        error.lines = data.count(b"\n", 0, kept)  # pyright: ignore[reportAttributeAccessIssue] (the count rides on the error)
        raise
    return data.count(b"\n")


def main(path: str, kinds: str) -> None:
    width = len(kinds)
    source = ReadAhead(sys.stdin.fileno())
    rows = 0
    with open(path, "ab", buffering=0) as out:
        while True:
            header = source.read(FRAME.size)
            if not header:
                break
            if len(header) < FRAME.size:
                sys.exit(f"{path}: input ended inside a frame header")
            n, n_text = FRAME.unpack(header)
            data = source.read(8 * n * width)
            cells = source.read(n_text)
            if len(data) < 8 * n * width or len(cells) < n_text:
                sys.exit(f"{path}: input ended inside a block of {n} rows")
            block = np.frombuffer(data, dtype=np.float64).reshape(n, width)
            strings = cells.decode("utf-8").split("\0") if "s" in kinds and n else ()
            try:
                rows += append_lines(out, format_block(block, kinds, strings))
            except OSError as error:
                print(f"{path}: {error.strerror}; {rows + error.lines} rows on disk, the rest did not fit",  # pyright: ignore[reportAttributeAccessIssue] (append_lines's count)
                      file=sys.stderr)
                sys.exit(FULL_EXIT)

