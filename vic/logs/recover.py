"""Unfinished logs: a run killed, or a disk that filled, leaves an MCAP file without its
summary and footer. It is still a stream of records, and every chunk before the cut is
whole; `vic-run recover BROKEN.mcap -o FIXED.mcap` rewrites those into a finished log (as
the Go `mcap recover` does), with the vic metadata marked as recovered."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from vic import outputs
from vic.errors import InputError
from vic.logs import topics as T

MAGIC = b"\x89MCAP0\r\n"


class RecoverError(InputError):
    """A file that is not an MCAP stream at all."""


def state(path: str | Path) -> str:
    """"finished" (MCAP's magic at both ends), "unfinished" (at the start only: a writer
    that did not close it) or "not mcap"."""
    with Path(path).open("rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            return "not mcap"
        f.seek(0, 2)
        if f.tell() < 2 * len(MAGIC):
            return "unfinished"
        f.seek(-len(MAGIC), 2)
        return "finished" if f.read() == MAGIC else "unfinished"


@dataclass
class Salvage:
    """What an MCAP stream holds up to its first incomplete record."""

    schemas: dict = field(default_factory=dict)  # id -> Schema
    channels: dict = field(default_factory=dict)  # id -> Channel
    messages: list = field(default_factory=list)  # Message records, in file order
    attachments: list = field(default_factory=list)
    metadata: list = field(default_factory=list)

    def count(self, topic: str) -> int:
        ids = {c.id for c in self.channels.values() if c.topic == topic}
        return sum(m.channel_id in ids for m in self.messages)


def salvage(path: str | Path) -> Salvage:
    """Every whole record of the file, in order, up to the first one cut short."""
    out = Salvage()
    try:
        with Path(path).open("rb") as f:
            for record in StreamReader(f).records:
                if isinstance(record, Schema):
                    out.schemas[record.id] = record
                elif isinstance(record, Channel):
                    out.channels[record.id] = record
                elif isinstance(record, Message):
                    out.messages.append(record)
                elif isinstance(record, Attachment):
                    out.attachments.append(record)
                elif isinstance(record, Metadata):
                    out.metadata.append(record)
    except OSError as exc:
        raise RecoverError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (McapError, EOFError, struct.error, ValueError) as exc:
        if not out.channels and not out.messages:
            raise RecoverError(f"{path}: not an MCAP log ({exc})") from None
        # the cut: what came before it is kept
    return out


def recover(broken: str | Path, out: str | Path) -> dict:
    """Write the whole records of `broken` as a finished log `out`; return its vic metadata."""
    found = salvage(broken)
    vic = {}
    for m in found.metadata:  # the last record has the last word
        if m.name == T.METADATA:
            vic.update(m.metadata)
    steps = found.count(T.JOINT_STATES)
    step = float(vic.get("step", "0.001"))
    vic.update(recovered="true", recovered_from=str(broken), complete_steps=str(steps),
               complete_until=f"{steps * step:.9g}")
    if vic.get("stop_reason", T.UNFINISHED) == T.UNFINISHED:  # the run never closed its log
        vic["stop_reason"] = f"cut short: recovered with {steps} complete steps"
    if "summary" not in vic:
        vic["summary"] = json.dumps({"steps": steps, "duration": steps * step})
    with outputs.writing(out, [broken]) as partial, partial.open("wb") as f:
        writer = Writer(f, compression=CompressionType.ZSTD)
        writer.start(profile="", library="vic recover")
        schema_ids = {sid: writer.register_schema(s.name, s.encoding, s.data)
                      for sid, s in found.schemas.items()}
        channel_ids = {cid: writer.register_channel(c.topic, c.message_encoding,
                                                    schema_ids.get(c.schema_id, 0), c.metadata)
                       for cid, c in found.channels.items()}
        for m in found.messages:
            writer.add_message(channel_ids[m.channel_id], m.log_time, m.data, m.publish_time,
                               m.sequence)
        for a in found.attachments:
            writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for m in found.metadata:
            if m.name != T.METADATA:
                writer.add_metadata(m.name, dict(m.metadata))
        writer.add_metadata(T.METADATA, vic)
        writer.finish()
    return vic
