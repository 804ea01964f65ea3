"""Child process of `qauv.cosim.engine.results.ResultWriter`: row blocks on stdin -> CSV rows appended to a file.

Usage: python -m qauv.cosim.engine.csv_sink PATH KINDS. KINDS has one letter per
column: r (Real: shortest round-trip form), i (Integer, Enumeration), b
(Boolean: 0 or 1), s (String, always quoted). Each block is a frame:
the number of rows and of String bytes (two little-endian uint64), the rows as
float64 (String columns as placeholders), then the String cells of the block,
row by row, separated by NUL. Each block is written and flushed before the
next is read; end of input ends the process. Standard library only, so that it
starts fast.
"""
import csv
import struct
import sys

FRAME = struct.Struct("<QQ")


def _int(x):
    return str(int(x))


def _bool(x):
    return "1" if x else "0"


def _format(kinds):
    """A function (rows, cells) -> CSV text for the column kinds."""
    if set(kinds) == {"r"}:
        return lambda rows, cells: "".join([",".join(map(repr, row)) + "\n" for row in rows])
    formats = [{"r": repr, "i": _int, "b": _bool}.get(k) for k in kinds]
    if "s" not in kinds:
        return lambda rows, cells: "".join([",".join([f(x) for f, x in zip(formats, row)]) + "\n" for row in rows])
    strings = [j for j, k in enumerate(kinds) if k == "s"]

    def with_strings(rows, cells):
        lines, k = [], 0
        for row in rows:
            line = [f(x) if f else None for f, x in zip(formats, row)]
            for j in strings:
                line[j] = '"' + cells[k].replace('"', '""') + '"'
                k += 1
            lines.append(",".join(line) + "\n")
        return "".join(lines)

    return with_strings


def main(path, kinds):
    width = len(kinds)
    text = _format(kinds)
    source = sys.stdin.buffer
    with open(path, "a", newline="") as out:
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
            rows = memoryview(data).cast("d", [n, width]).tolist() if n else []
            out.write(text(rows, cells.decode("utf-8").split("\0") if n_text or "s" in kinds else []))
            out.flush()


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
