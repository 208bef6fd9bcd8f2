"""An MCAP file written a chunk at a time: the container of a run's log (vic.logs.writer).

The Foxglove SDK's MCAP writer takes one message per call: 5.4 us a step for a log's four
every-step messages, of which compressing them is about 3 (timed by hand on a give_water
log). Here a chunk's every-step messages of one channel are one numpy array of fixed-size
records, filled column by column, and the few others are packed one by one. The records
themselves are the `mcap` library's (mcap.records) but for the Message records of a chunk,
which are laid out as the MCAP spec has them: opcode (1 byte), record length (uint64),
channel id (uint16), sequence (uint32), log time and publish time (uint64 ns), then the
message's bytes; all little-endian. A finished chunk may be compressed and written by the
file's own thread while the caller builds the next one (zstd, the CRC and the writes
release the GIL); any other record waits for it (`_record`), so the file keeps its order.

A file holds, in order: the magic, the Header, Schema and Channel records as they are
registered, Attachments and Metadata as they come, and each chunk (zstd, level 1) with its
Message Index records right after it; closing adds Data End, the summary (schemas,
channels, statistics, chunk, attachment and metadata indexes, and their Summary Offsets),
the Footer and the magic. A file cut short holds every chunk written before the cut
(vic.logs.recover finishes it). The first OSError is kept in `error` and raised (a chunk's
by the next call that writes, or by close); nothing is written after it.
"""

from __future__ import annotations

import concurrent.futures
import struct
import zlib
from pathlib import Path

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.records import (Attachment, AttachmentIndex, Channel, Chunk, ChunkIndex, DataEnd,
                          Footer, Header, Metadata, MetadataIndex, Schema, Statistics,
                          SummaryOffset)

MAGIC = b"\x89MCAP0\r\n"
MESSAGE = 0x05  # the Message record's opcode
MESSAGE_INDEX = 0x07
HEAD = "<BQHIQQ"  # a Message record up to its data: opcode, length, channel, sequence, times
HEAD_SIZE = struct.calcsize(HEAD)  # 31 bytes
HEAD_LENGTH = HEAD_SIZE - 9  # a Message record's length field counts from the channel on
INDEX_HEAD = "<BQHI"  # a Message Index record up to its entries


def record_dtype(size: int) -> np.dtype:
    """A Message record whose data is `size` bytes, as one numpy record."""
    return np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"),
                     ("sequence", "<u4"), ("log_time", "<u8"), ("publish_time", "<u8"),
                     ("data", "u1", (size,))])


class McapFile:
    """One MCAP file, open for writing; `library` goes into its Header."""

    def __init__(self, path: str | Path, library: str):
        self.path = Path(path)
        self.error: OSError | None = None
        self._file = self.path.open("wb", buffering=1 << 20)
        self._compress = zstandard.ZstdCompressor(level=1).compress
        # end_chunk(background=True): the chunk compressed and written in this thread (zstd
        # and the writes release the GIL) while the next one is built, on another core
        self._thread = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="mcap")
        self._pending: concurrent.futures.Future | None = None
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._counts: dict[int, int] = {}  # channel id -> messages
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._new_chunk()
        self._write(MAGIC)
        self._record(Header(profile="", library=library))

    # -- the data section ------------------------------------------------------------------
    def schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema; its id."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._record(schema)
        return schema.id

    def channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """Register a channel; its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic, schema_id=schema_id,
                          message_encoding=message_encoding, metadata={})
        self._channels.append(channel)
        self._counts[channel.id] = 0
        self._record(channel)
        return channel.id

    def message(self, channel: int, log_time: int, data: bytes) -> None:
        """One message into the chunk being built (its publish time is its log time)."""
        sequence = self._counts[channel]
        self._parts.append(struct.pack(HEAD, MESSAGE, HEAD_LENGTH + len(data), channel,
                                       sequence, log_time, log_time) + data)
        self._singles.setdefault(channel, []).append((log_time, self._size))
        self._size += HEAD_SIZE + len(data)
        self._counts[channel] = sequence + 1
        self._times(log_time, log_time)

    def messages(self, channel: int, log_times: np.ndarray, data: np.ndarray) -> None:
        """n messages of `data` (n, size) uint8 bytes each at log_times (n,) ns, ascending,
        into the chunk being built: one numpy array of records."""
        n, size = data.shape
        if not n:
            return
        sequence = self._counts[channel]
        records = np.empty(n, record_dtype(size))
        records["opcode"] = MESSAGE
        records["length"] = HEAD_LENGTH + size
        records["channel"] = channel
        records["sequence"] = np.arange(sequence, sequence + n)
        records["log_time"] = records["publish_time"] = log_times
        records["data"] = data
        offsets = self._size + np.arange(n, dtype=np.uint64) * np.uint64(records.itemsize)
        self._bulk.setdefault(channel, []).append(
            np.column_stack([log_times.astype(np.uint64), offsets]))
        self._parts.append(records.tobytes())
        self._size += n * records.itemsize
        self._counts[channel] = sequence + n
        self._times(int(log_times[0]), int(log_times[-1]))

    def _times(self, first: int, last: int) -> None:
        if self._first is None or first < self._first:
            self._first = first
        if self._last is None or last > self._last:
            self._last = last

    def _message_index(self) -> dict[int, bytes]:
        """channel -> its entries (log time, offset; uint64 each) in the chunk being built,
        in log-time order (bulk and single messages of one channel interleaved by time)."""
        entries = {}
        for channel in {**self._bulk, **self._singles}:
            parts = [*self._bulk.get(channel, []),
                     np.array(self._singles.get(channel, []), np.uint64).reshape(-1, 2)]
            index = np.concatenate(parts)
            index = index[np.argsort(index[:, 0], kind="stable")]
            entries[channel] = index.astype("<u8").tobytes()
        return entries

    def end_chunk(self, background: bool = False) -> None:
        """Compress the chunk being built and write it and its Message Index records, after
        the chunk before; `background`: in the file's thread, returning at once."""
        if not self._parts:
            return
        job = (self._parts, self._first, self._last, self._message_index())
        self._wait()
        self._new_chunk()
        if background:
            self._pending = self._thread.submit(self._write_chunk, *job)
        else:
            self._write_chunk(*job)

    def _write_chunk(self, parts: list, first: int, last: int, index: dict) -> None:
        """A chunk of `parts` (records) and its Message Index records (in line, or in the
        file's thread)."""
        records = b"".join(parts)
        chunk = Chunk(compression="zstd", data=self._compress(records),
                      message_start_time=first, message_end_time=last,
                      uncompressed_crc=zlib.crc32(records), uncompressed_size=len(records))
        start, length = self._put(chunk)
        at, offsets, indexes = start + length, {}, []
        for channel, entries in index.items():
            offsets[channel] = at
            indexes.append(struct.pack(INDEX_HEAD, MESSAGE_INDEX, 6 + len(entries), channel,
                                       len(entries)) + entries)
            at += len(indexes[-1])
        self._write(b"".join(indexes))
        self._io(self._file.flush)  # on disk: a writer killed now loses no step handed to it
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=first, message_end_time=last, chunk_start_offset=start,
            chunk_length=length, message_index_offsets=offsets,
            message_index_length=at - start - length, compression="zstd",
            compressed_size=len(chunk.data), uncompressed_size=len(records)))

    def _wait(self) -> None:
        """The chunk the file's thread is writing, written; its OSError raised here."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def _new_chunk(self) -> None:
        self._parts: list[bytes] = []  # the chunk's records, in order
        self._size = 0  # their total length
        self._bulk: dict[int, list] = {}  # channel -> arrays (n, 2) of log time, offset
        self._singles: dict[int, list] = {}  # channel -> [(log time, offset)]
        self._first = self._last = None  # the chunk's first and last log time

    def attachment(self, name: str, media_type: str, data: bytes, log_time: int = 0) -> None:
        start, length = self._record(Attachment(create_time=0, log_time=log_time, name=name,
                                         media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(
            offset=start, length=length, create_time=0, log_time=log_time,
            data_size=len(data), name=name, media_type=media_type))

    def metadata(self, name: str, values: dict[str, str]) -> None:
        start, length = self._record(Metadata(name=name, metadata=values))
        self._metadata_indexes.append(MetadataIndex(offset=start, length=length, name=name))

    # -- the end -----------------------------------------------------------------------------
    def close(self) -> None:
        """Finish the file: the last chunk, Data End, the summary, the Footer, the magic.
        After a failed write only the file is closed (what it holds stays recoverable)."""
        try:
            if self.error is None:
                self.end_chunk()
                self._record(DataEnd(data_section_crc=0))
                self._summary()
        finally:
            self._thread.shutdown()  # after the chunk it may still be writing
            self._io(self._file.close)

    def _summary(self) -> None:
        start = self._file.tell()
        builder, offsets = RecordBuilder(), []
        groups = [(0x03, self._schemas), (0x04, self._channels),
                  (0x0B, [Statistics(
                      attachment_count=len(self._attachment_indexes),
                      channel_count=len(self._channels),
                      channel_message_counts=dict(self._counts),
                      chunk_count=len(self._chunk_indexes),
                      message_count=sum(self._counts.values()),
                      message_start_time=min((c.message_start_time for c in self._chunk_indexes),
                                             default=0),
                      message_end_time=max((c.message_end_time for c in self._chunk_indexes),
                                           default=0),
                      metadata_count=len(self._metadata_indexes),
                      schema_count=len(self._schemas))]),
                  (0x08, self._chunk_indexes), (0x0A, self._attachment_indexes),
                  (0x0D, self._metadata_indexes)]
        for opcode, records in groups:
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=start + group_start,
                                         group_length=builder.count - group_start))
        offset_start = start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(struct.pack("<BQQQ", 0x02, 20, start, offset_start), zlib.crc32(summary))
        self._write(summary)
        self._record(Footer(summary_start=start, summary_offset_start=offset_start,
                            summary_crc=crc))
        self._write(MAGIC)

    # -- bytes into the file -----------------------------------------------------------------
    def _record(self, record) -> tuple[int, int]:
        """Write a record once the chunk the file's thread may be writing is written (so
        records go into the file in order); its offset and length."""
        self._wait()
        return self._put(record)

    def _put(self, record) -> tuple[int, int]:
        """Write a record now (the file's thread writes its chunk so); its offset and length."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        start = self._file.tell()
        self._write(data)
        return start, len(data)

    def _write(self, data: bytes) -> None:
        if self.error is not None:
            raise self.error
        self._io(self._file.write, data)

    def _io(self, call, *args) -> None:
        """A call on the file; its OSError kept in `error` (the first one) and raised."""
        try:
            call(*args)
        except OSError as exc:
            self.error = self.error or exc
            raise
