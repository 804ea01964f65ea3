"""The block writer of MCAP files (qauv.studies.ros2.blocks), read back with the `mcap` library's readers (streamed in
file order with CRC checks, and through the summary) and its message indexes followed by hand."""
import io
import struct
import zlib

import numpy as np
import pytest

pytest.importorskip("mcap")
import zstandard  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap.records import Message  # noqa: E402
from mcap.stream_reader import StreamReader  # noqa: E402

from qauv.studies.ros2.blocks import MAGIC, BlockWriter  # noqa: E402


def written(chunk_size):
    """An MCAP file of three blocks (a dense channel of 5-byte and one of 3-byte messages, two sparse ones, one of
    them twice in a row's place), and the messages it must hold in file order: (channel, sequence, log time,
    data)."""
    rng = np.random.default_rng(7)
    out = io.BytesIO()
    writer = BlockWriter(out, chunk_size=chunk_size, profile="ros2", library="test")
    schema = writer.register_schema("a/msg/A", "ros2msg", b"float64 x")
    a, b = writer.register_channel("/a", "cdr", schema), writer.register_channel("/b", "cdr", schema)
    c, d = writer.register_channel("/c", "cdr", schema), writer.register_channel("/d", "cdr", 0, {"k": "v"})
    writer.add_metadata("run", {"key": "value"})
    expected, sequence, t0 = [], {a: 0, b: 0, c: 0, d: 0}, 0
    for n, c_rows, d_rows in ((4, [0, 3], [3]), (6, [], [0, 2]), (5, [1, 4], [1])):
        times = t0 + 10 * np.arange(n)
        t0 += 10 * n
        data = {a: rng.integers(0, 256, (n, 5), dtype=np.uint8), b: rng.integers(0, 256, (n, 3), dtype=np.uint8),
                c: rng.integers(0, 256, (len(c_rows), 11), dtype=np.uint8),
                d: rng.integers(0, 256, (len(d_rows), 2), dtype=np.uint8)}
        dense = [(k, data[k].shape[1], lambda out, d=data[k]: np.copyto(out, d)) for k in (a, b)]
        writer.add_rows(times, dense, [(c, c_rows, data[c]), (d, d_rows, data[d])])
        for k in range(n):
            for channel, rows in ((a, range(n)), (b, range(n)), (c, c_rows), (d, d_rows)):
                if k in rows:
                    expected.append((channel, sequence[channel], int(times[k]), data[channel][list(rows).index(k)]
                                     .tobytes()))
                    sequence[channel] += 1
    writer.finish()
    return out.getvalue(), expected


@pytest.mark.parametrize("chunk_size", [1, 100, 1 << 20])
def test_streamed_in_file_order_with_its_crcs(chunk_size):
    data, expected = written(chunk_size)
    records = list(StreamReader(io.BytesIO(data), validate_crcs=True).records)
    messages = [(m.channel_id, m.sequence, m.log_time, m.data) for m in records if isinstance(m, Message)]
    assert messages == expected
    assert all(m.publish_time == m.log_time for m in records if isinstance(m, Message))


@pytest.mark.parametrize("chunk_size", [1, 100, 1 << 20])
def test_the_summary_indexes_the_file(chunk_size):
    data, expected = written(chunk_size)
    reader = make_reader(io.BytesIO(data), validate_crcs=True)
    summary = reader.get_summary()
    statistics = summary.statistics
    assert statistics.message_count == len(expected) and statistics.channel_message_counts == {1: 15, 2: 15, 3: 4,
                                                                                               4: 4}
    assert (statistics.message_start_time, statistics.message_end_time) == (0, 140)
    assert statistics.chunk_count == len(summary.chunk_indexes) == {1: 3, 100: 3, 1 << 20: 1}[chunk_size]
    assert [c.topic for c in summary.channels.values()] == ["/a", "/b", "/c", "/d"]
    assert summary.channels[4].metadata == {"k": "v"} and summary.schemas[1].data == b"float64 x"
    assert [(m.name, m.metadata) for m in reader.iter_metadata()] == [("run", {"key": "value"})]
    found = [(m.channel_id, m.sequence, m.log_time, m.data) for _, _, m in reader.iter_messages(log_time_order=False)]
    assert found == expected


@pytest.mark.parametrize("chunk_size", [1, 1 << 20])
def test_message_indexes_and_the_footer_by_hand(chunk_size):
    """Each chunk's message indexes point at its Message records (channel, log time), every one once; the footer's
    CRC is that of the summary and the footer up to it (the MCAP specification)."""
    data, expected = written(chunk_size)
    summary = make_reader(io.BytesIO(data)).get_summary()
    seen = []
    for index in summary.chunk_indexes:
        chunk = data[index.chunk_start_offset:index.chunk_start_offset + index.chunk_length]
        assert chunk[0] == 0x06
        # opcode, length; start, end, uncompressed size; CRC; "zstd"; the records' length, the records
        (size,) = struct.unpack_from("<Q", chunk, 9 + 8 * 3 + 4 + 4 + 4)
        records = zstandard.ZstdDecompressor().decompress(chunk[9 + 8 * 3 + 4 + 4 + 4 + 8:][:size])
        assert len(records) == index.uncompressed_size
        for channel, offset in index.message_index_offsets.items():
            opcode, _, channel_id, length = struct.unpack_from("<BQHI", data, offset)
            assert (opcode, channel_id) == (0x07, channel)
            pairs = np.frombuffer(data, "<u8", length // 8, offset + 15).reshape(-1, 2)
            assert np.all(np.diff(pairs[:, 0].astype(np.int64)) >= 0)
            for log_time, at in pairs.tolist():
                op, _, ch, sequence, log = struct.unpack_from("<BQHIQ", records, at)
                assert (op, ch, log) == (0x05, channel, log_time)
                seen.append((ch, sequence))
    assert sorted(seen) == sorted((c, s) for c, s, _, _ in expected)
    assert data.endswith(MAGIC)
    summary_start, _, crc = struct.unpack_from("<QQI", data, len(data) - 8 - 20)
    assert crc == zlib.crc32(data[summary_start:len(data) - 8 - 4])
