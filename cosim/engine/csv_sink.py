"""Child process of `qauv.cosim.engine.results.ResultWriter`: raw float64 rows on stdin -> CSV rows appended to a file.

Usage: python -m qauv.cosim.engine.csv_sink PATH WIDTH. Each block read is written and
flushed before the next is read; end of input ends the process. Standard
library only, so that it starts fast.
"""
import sys


def main(path, width):
    row_bytes = 8 * width
    pending = b""
    source = sys.stdin.buffer
    with open(path, "a", newline="") as out:
        while True:
            data = source.read1(1 << 20)
            if not data:
                break
            data = pending + data
            usable = len(data) - len(data) % row_bytes
            pending = data[usable:]
            if usable:
                rows = memoryview(data)[:usable].cast("d", [usable // row_bytes, width]).tolist()
                out.write("".join([",".join(map(repr, row)) + "\n" for row in rows]))
                out.flush()
    if pending:
        sys.exit(f"{path}: input ended inside a row ({len(pending)} of {row_bytes} bytes)")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
