"""Child process of `qauv.cosim.engine.results.ResultWriter`: raw float64 rows on stdin -> CSV rows appended to a file.

Usage: python -m qauv.cosim.engine.csv_sink PATH WIDTH. Each block read is written and
flushed before the next is read; end of input ends the process.

Numbers are written in their shortest round-trip form: the digits of Python's
repr, formatted by orjson's compiled shortest-digits (Ryu) formatter, about
twenty times faster than repr. The notation may differ from repr's
(1e-7 for 1e-07, 0.000025 for 2.5e-05); every number reads back to the exact
double. NaN and infinities, which orjson cannot write, are written with repr
(nan, inf, -inf) in the rows that hold them.
"""
import sys

import numpy as np
import orjson


def format_rows(rows):
    """CSV text (bytes, one line per row, comma-separated) of a (rows, width) float64 array."""
    text = orjson.dumps(rows, option=orjson.OPT_SERIALIZE_NUMPY)[2:-2].replace(b"],[", b"\n") + b"\n"
    if b"null" not in text:
        return text
    lines = text.splitlines(keepends=True)
    for i in np.flatnonzero(~np.isfinite(rows).all(axis=1)):
        lines[i] = (",".join(map(repr, rows[i].tolist())) + "\n").encode()
    return b"".join(lines)


def main(path, width):
    row_bytes = 8 * width
    pending = b""
    source = sys.stdin.buffer
    with open(path, "ab") as out:
        while True:
            data = source.read1(1 << 20)
            if not data:
                break
            data = pending + data
            usable = len(data) - len(data) % row_bytes
            pending = data[usable:]
            if usable:
                out.write(format_rows(np.frombuffer(data, dtype=np.float64, count=usable // 8).reshape(-1, width)))
                out.flush()
    if pending:
        sys.exit(f"{path}: input ended inside a row ({len(pending)} of {row_bytes} bytes)")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
