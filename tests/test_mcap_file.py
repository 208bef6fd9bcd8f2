"""vic.logs.mcap_file against the mcap library's readers (the seeking one, CRCs checked, and
the stream one) and the MCAP spec's byte layout, read here by hand."""

import struct

import numpy as np
import pytest
import zstandard
from mcap.reader import SeekingReader
from mcap.stream_reader import StreamReader

from vic.logs.mcap_file import McapFile
from vic.logs.recover import salvage


def _write(path, chunks: int = 3) -> dict:
    """A file of `chunks` chunks, each with 50 messages of two channels in bulk (data of 12
    and 7 bytes) and a few single ones, an attachment and metadata, every other chunk
    written in the file's thread; what it holds."""
    f = McapFile(path, "test")
    bulk = f.channel("/bulk", "protobuf", f.schema("Bulk", "protobuf", b"\x01\x02"))
    side = f.channel("/side", "json", f.schema("Side", "jsonschema", b"{}"))
    other = f.channel("/other", "protobuf", 1)
    f.attachment("a.txt", "text/plain", b"hello")
    f.metadata("vic", {"key": "value"})
    held = {"/bulk": [], "/side": [], "/other": []}
    rng = np.random.default_rng(0)
    for c in range(chunks):
        times = np.arange(c * 50, (c + 1) * 50, dtype=np.int64) * 1_000_000
        for channel, topic, size in ((bulk, "/bulk", 12), (other, "/other", 7)):
            data = rng.integers(0, 256, (50, size), dtype=np.uint8)
            f.messages(channel, times, data)
            held[topic] += [(int(t), row.tobytes()) for t, row in zip(times, data)]
        for t in times[::10].tolist():
            body = f'{{"t": {t}}}'.encode()
            f.message(side, t, body)
            held["/side"].append((t, body))
        f.end_chunk(background=c % 2 == 1)  # the odd ones in the file's thread
        if c == 1:
            f.metadata("late", {"after": "chunk 1"})  # written once chunk 1 is
    f.close()
    return held


def test_the_mcap_library_reads_back_every_message_crcs_checked(tmp_path):
    held = _write(tmp_path / "a.mcap")
    with open(tmp_path / "a.mcap", "rb") as stream:
        reader = SeekingReader(stream, validate_crcs=True)
        summary = reader.get_summary()
        read = {topic: [] for topic in held}
        sequences = {topic: [] for topic in held}
        last = -1
        for _, channel, message in reader.iter_messages(log_time_order=True):
            assert message.log_time >= last and message.publish_time == message.log_time
            last = message.log_time
            read[channel.topic].append((message.log_time, message.data))
            sequences[channel.topic].append(message.sequence)
        assert {t: sorted(m) for t, m in read.items()} == held
        assert all(s == list(range(len(s))) for s in sequences.values())
        stats = summary.statistics
        assert stats.message_count == 2 * 150 + 15 and stats.chunk_count == 3
        assert (stats.message_start_time, stats.message_end_time) == (0, 149_000_000)
        assert [a.name for a in summary.attachment_indexes] == ["a.txt"]
        assert next(reader.iter_attachments()).data == b"hello"
        assert next(reader.iter_metadata()).metadata == {"key": "value"}
        assert {c.topic for c in summary.channels.values()} == set(held)
        assert reader.get_header().library == "test"
    with open(tmp_path / "a.mcap", "rb") as stream:
        records = list(StreamReader(stream, validate_crcs=True).records)
    assert type(records[-1]).__name__ == "Footer"


def test_each_message_index_entry_points_at_its_message_in_the_chunk(tmp_path):
    _write(tmp_path / "a.mcap")
    data = (tmp_path / "a.mcap").read_bytes()
    with open(tmp_path / "a.mcap", "rb") as stream:
        summary = SeekingReader(stream).get_summary()
    ids = {c.topic: c.id for c in summary.channels.values()}
    for index in summary.chunk_indexes:
        # the Chunk record (spec): opcode 0x06, length, start, end, size, crc, compression, data
        at = index.chunk_start_offset
        assert data[at] == 0x06
        start, end, size, crc, name_length = struct.unpack_from("<QQQII", data, at + 9)
        at += 9 + 32
        compression = data[at:at + name_length].decode()
        (length,) = struct.unpack_from("<Q", data, at + name_length)
        records = zstandard.ZstdDecompressor().decompress(
            data[at + name_length + 8:at + name_length + 8 + length], max_output_size=size)
        assert compression == "zstd" and len(records) == size
        for channel, offset in index.message_index_offsets.items():
            assert data[offset] == 0x07  # a Message Index record
            _, _, channel_id, entries = struct.unpack_from("<BQHI", data, offset)
            assert channel_id == channel
            for k in range(entries // 16):
                log_time, where = struct.unpack_from("<QQ", data, offset + 15 + 16 * k)
                opcode, _, message_channel, _, message_time = struct.unpack_from(
                    "<BQHIQ", records, where)
                assert (opcode, message_channel, message_time) == (0x05, channel, log_time)
                assert start <= log_time <= end
        assert set(index.message_index_offsets) == set(ids.values())


@pytest.mark.parametrize("cut", [0.5, 0.9])
def test_a_file_cut_short_keeps_its_whole_chunks(tmp_path, cut):
    held = _write(tmp_path / "a.mcap", chunks=4)
    data = (tmp_path / "a.mcap").read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[:int(len(data) * cut)])
    found = salvage(tmp_path / "cut.mcap")
    topics = {c.id: c.topic for c in found.channels.values()}
    got = sorted((topics[m.channel_id], m.log_time, m.data) for m in found.messages)
    whole = sorted((t, time, d) for t, messages in held.items() for time, d in messages)
    assert got and set(got) <= set(whole) and len(got) % 105 == 0  # whole chunks only


@pytest.mark.parametrize("background", [False, True])
def test_a_failed_write_is_kept_and_nothing_follows(tmp_path, background):
    f = McapFile(tmp_path / "a.mcap", "test")
    channel = f.channel("/x", "json", 0)
    f.message(channel, 0, b"{}")

    class Full:
        def write(self, data):
            raise OSError(28, "No space left on device")

        def __getattr__(self, name):
            return getattr(real, name)
    real, f._file = f._file, Full()
    if background:
        f.end_chunk(background=True)  # the chunk's write fails in the file's thread ...
        with pytest.raises(OSError, match="No space"):
            f.metadata("vic", {})  # ... and is raised by the next call that writes
    else:
        with pytest.raises(OSError, match="No space"):
            f.end_chunk()
    assert f.error.errno == 28
    with pytest.raises(OSError):
        f.metadata("vic", {})
    f.close()  # closes the file only
    assert real.closed
