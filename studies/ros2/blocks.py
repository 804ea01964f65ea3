"""An MCAP writer that takes whole blocks of rows of messages at once (numpy), for `qauv run --mcap`.

The `mcap` library's Writer takes one message per Python call, several µs
each: at the six messages a step of the recording, several times the cost
of the whole simulation (docs/ros2.md). Our messages come in blocks of rows, each topic
with one message of a fixed size per row (or per chosen row), so the Message
records of a block are built as one numpy array: a row's records side by
side, the rows one after the other, in log-time order; the message indexes
are arithmetic on the same offsets. The other records (header, schemas,
channels, metadata, chunks, the summary and footer) are written with the
`mcap` library's own record classes, once each. The layout is MCAP's
(https://mcap.dev/spec): schemas, channels and metadata in the data section
outside chunks, messages in zstd chunks each followed by its message
indexes; the summary repeats the schemas and channels and holds the
statistics, chunk indexes and metadata indexes, with summary offsets; CRCs
of the data section, of each chunk's records and of the summary.
"""
from __future__ import annotations

import struct
import zlib
from typing import IO, TYPE_CHECKING

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping, Sequence

    from mcap.records import McapRecord
    from numpy.typing import ArrayLike, NDArray

MAGIC = b"\x89MCAP0\r\n"
#: zstd's level for the chunks: on the 600-s recording's chunks a fast (negative) level compresses 1.5 times as fast
#: as level 1 and twice as fast as the library's default 3, the file 5 % larger.
ZSTD_LEVEL = -3
#: Bytes of a Message record before its data: opcode, length, channel id, sequence, log time, publish time.
MESSAGE_PREFIX = 1 + 8 + 2 + 4 + 8 + 8


def message_records(channel: int, sequence: int, log_times: NDArray[np.int64], size: int,
                    out: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
    """(n, MESSAGE_PREFIX + size) uint8: the Message records of channel `channel` with sequence numbers from
    `sequence` on, log (and publish) times `log_times` (n,) in ns, and `size` bytes of data each, left for the
    caller to fill (`out[:, MESSAGE_PREFIX:]`); written into `out` (a view of that shape, e.g. columns of a block's
    rows) when given."""
    n = len(log_times)
    out = np.empty((n, MESSAGE_PREFIX + size), np.uint8) if out is None else out
    out[:, 0] = Opcode.MESSAGE
    for start, kind, value in ((1, "<u8", MESSAGE_PREFIX - 9 + size), (9, "<u2", channel),
                               (11, "<u4", sequence + np.arange(n)), (15, "<u8", log_times), (23, "<u8", log_times)):
        out[:, start:start + np.dtype(kind).itemsize].view(kind)[:, 0] = value
    return out


def message_index(channel: int, log_times: NDArray[np.int64], offsets: NDArray[np.int64]) -> bytes:
    """The bytes of a Message Index record: channel `channel`'s messages at `log_times` (ns), found at `offsets` in
    their chunk's uncompressed records."""
    pairs = np.column_stack([log_times, offsets]).astype("<u8")
    return struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 2 + 4 + pairs.nbytes, channel, pairs.nbytes) + pairs.tobytes()


def _bytes(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


class BlockWriter:
    """An MCAP file on the binary stream `out`, written by blocks of rows (add_rows); finish() closes it.

    Parameters
    ----------
    out : binary file
        Written sequentially (its position is tracked here).
    chunk_size : int
        A chunk is written once its records reach this many (uncompressed) bytes, at the end of a block.
    profile, library : str
        The Header record's fields ("ros2" for ROS 2 messages in CDR).
    """

    def __init__(self, out: IO[bytes], chunk_size: int = 1 << 20, profile: str = "", library: str = "") -> None:
        self.out, self.chunk_size = out, chunk_size
        self.compressor = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        self.position, self.crc = 0, 0
        self.schemas: list[Schema] = []
        self.channels: list[Channel] = []
        self.metadata_indexes: list[MetadataIndex] = []
        self.chunk_indexes: list[ChunkIndex] = []
        self.sequences: dict[int, int] = {}
        self.counts: dict[int, int] = {}
        self.times: tuple[int, int] | None = None  # (first, last) log time of all messages
        self._reset_chunk()
        self._write(MAGIC)
        self._write(_bytes(Header(profile=profile, library=library)))

    def _write(self, data: bytes) -> None:
        self.out.write(data)
        self.crc = zlib.crc32(data, self.crc)
        self.position += len(data)

    def _reset_chunk(self) -> None:
        self.segments: list[NDArray[np.uint8]] = []
        self.pending = 0
        self.indexes: dict[int, list[tuple[NDArray[np.int64], NDArray[np.int64]]]] = {}
        self.chunk_times: tuple[int, int] | None = None

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """The id of a new schema (written at once, outside chunks)."""
        schema = Schema(id=len(self.schemas) + 1, name=name, encoding=encoding, data=data)
        self.schemas.append(schema)
        self._write(_bytes(schema))
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: Mapping[str, str] | None = None) -> int:
        """The id of a new channel (written at once, outside chunks)."""
        channel = Channel(id=len(self.channels) + 1, topic=topic, message_encoding=message_encoding,
                          metadata=dict(metadata or {}), schema_id=schema_id)
        self.channels.append(channel)
        self.sequences[channel.id] = self.counts[channel.id] = 0
        self._write(_bytes(channel))
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """A Metadata record {str: str} `data` named `name`, indexed in the summary."""
        record = _bytes(Metadata(name=name, metadata=data))
        self.metadata_indexes.append(MetadataIndex(offset=self.position, length=len(record), name=name))
        self._write(record)

    def add_rows(self, log_times: ArrayLike, dense: Sequence[tuple[int, int, Callable[[NDArray[np.uint8]], object]]],
                 sparse: Iterable[tuple[int, Sequence[int] | NDArray[np.integer], NDArray[np.uint8]]] = ()) -> None:
        """The messages of a block of rows at `log_times` (n,) ns, non-decreasing and not before earlier blocks'.

        dense: [(channel, size, fill)], a message of `size` bytes of each channel at every row, whose data fill(out)
        writes into the (n, size) uint8 view `out` of the records (no copy); sparse: [(channel, rows (m,) increasing
        row numbers, data (m, size) uint8)], a message at those rows only, after the row's dense ones.
        """
        log_times = np.asarray(log_times, dtype=np.int64)
        n = len(log_times)
        if n == 0:
            return
        widths = [MESSAGE_PREFIX + size for _, size, _ in dense]
        width = sum(widths)
        rows = np.empty((n, width), np.uint8)  # a row's records side by side
        for (c, size, fill), start, end in zip(dense, np.cumsum([0] + widths), np.cumsum(widths)):
            fill(message_records(c, self._take(c, n), log_times, size, out=rows[:, start:end])[:, MESSAGE_PREFIX:])
        sparse = [(c, np.asarray(r, dtype=np.int64), self._sparse_records(c, log_times[r], d)) for c, r, d in sparse
                  if len(r)]
        extra = np.zeros(n, np.int64)  # bytes of sparse records after each row's dense ones
        for _, r, records in sparse:
            np.add.at(extra, r, records.shape[1])
        starts = self.pending + np.arange(n) * width + np.concatenate([[0], np.cumsum(extra)[:-1]])
        prefix = 0
        for (c, _, _), size in zip(dense, widths):
            self._index(c, log_times, starts + prefix)
            prefix += size
        after = starts + width  # where the next sparse record of each row goes
        placed = []
        for c, r, records in sparse:
            self._index(c, log_times[r], after[r])
            placed += [(int(k), records[j]) for j, k in enumerate(r.tolist())]
            after[r] += records.shape[1]
        placed.sort(key=lambda item: item[0])  # stable: a row's sparse records in the order of `sparse`
        done = 0
        for k, record in placed:
            if k + 1 > done:
                self.segments.append(rows[done:k + 1].reshape(-1))
                done = k + 1
            self.segments.append(record)
        if done < n:
            self.segments.append(rows[done:].reshape(-1))
        self.pending += n * width + int(extra.sum())
        first, last = int(log_times[0]), int(log_times[-1])
        self.chunk_times = (first, last) if self.chunk_times is None else (self.chunk_times[0], last)
        self.times = (first, last) if self.times is None else (self.times[0], last)
        if self.pending >= self.chunk_size:
            self._finish_chunk()

    def _sparse_records(self, channel: int, log_times: NDArray[np.int64], data: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The Message records of a sparse channel's messages `data` (m, size) at `log_times`."""
        records = message_records(channel, self._take(channel, len(data)), log_times, data.shape[1])
        records[:, MESSAGE_PREFIX:] = data
        return records

    def _take(self, channel: int, n: int) -> int:
        """The first sequence number of channel's next n messages."""
        first = self.sequences[channel]
        self.sequences[channel] += n
        self.counts[channel] += n
        return first

    def _index(self, channel: int, log_times: NDArray[np.int64], offsets: NDArray[np.int64]) -> None:
        self.indexes.setdefault(channel, []).append((log_times, offsets))

    def _finish_chunk(self) -> None:
        """The pending records as a zstd Chunk record, its Message Index records, and its Chunk Index."""
        if not self.pending:
            return
        compressor, crc, parts = self.compressor.compressobj(size=self.pending), 0, []
        # (a segment is an ndarray, a buffer: numpy's stubs declare its __buffer__ for Python >= 3.12 only)
        for segment in self.segments:  # not joined first: one pass over the records fewer
            crc = zlib.crc32(segment, crc)  # pyright: ignore[reportArgumentType]
            parts.append(compressor.compress(segment))  # pyright: ignore[reportArgumentType]
        compressed = b"".join(parts) + compressor.flush()
        assert self.chunk_times is not None  # set with the first pending records
        start, end = self.chunk_times
        chunk = _bytes(Chunk(compression="zstd", data=compressed, message_start_time=start, message_end_time=end,
                             uncompressed_crc=crc, uncompressed_size=self.pending))
        chunk_start = self.position
        self._write(chunk)
        offsets, indexes = {}, []
        for channel, parts in self.indexes.items():
            offsets[channel] = self.position + sum(len(b) for b in indexes)
            indexes.append(message_index(channel, np.concatenate([t for t, _ in parts]),
                                         np.concatenate([o for _, o in parts])))
        indexes = b"".join(indexes)
        self._write(indexes)
        self.chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=chunk_start, chunk_length=len(chunk),
            message_index_offsets=offsets, message_index_length=len(indexes), compression="zstd",
            compressed_size=len(compressed), uncompressed_size=self.pending))
        self._reset_chunk()

    def finish(self) -> None:
        """The last chunk, the Data End record, the summary (schemas, channels, statistics, chunk and metadata
        indexes, summary offsets), the footer and the closing magic."""
        self._finish_chunk()
        self._write(_bytes(DataEnd(data_section_crc=self.crc)))
        summary_start = self.position
        groups = [(Opcode.SCHEMA, self.schemas), (Opcode.CHANNEL, self.channels),
                  (Opcode.STATISTICS, [self._statistics()]), (Opcode.CHUNK_INDEX, self.chunk_indexes),
                  (Opcode.METADATA_INDEX, self.metadata_indexes)]
        summary, summary_offsets = b"", []
        for opcode, records in groups:
            group = b"".join(_bytes(r) for r in records)
            if group:
                summary_offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + len(summary),
                                                     group_length=len(group)))
            summary += group
        summary_offset_start = summary_start + len(summary)
        summary += b"".join(_bytes(o) for o in summary_offsets)
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start),
                         zlib.crc32(summary))
        self.out.write(summary)
        self.out.write(_bytes(Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
                                     summary_crc=crc)))
        self.out.write(MAGIC)

    def _statistics(self) -> Statistics:
        first, last = self.times or (0, 0)
        return Statistics(message_count=sum(self.counts.values()), schema_count=len(self.schemas),
                          channel_count=len(self.channels), attachment_count=0,
                          metadata_count=len(self.metadata_indexes), chunk_count=len(self.chunk_indexes),
                          message_start_time=first, message_end_time=last,
                          channel_message_counts=dict(self.counts))
