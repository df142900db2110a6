"""Reading an MCAP file record by record, checking everything, keeping what is good.

:class:`Salvage` walks the top-level records of a (possibly damaged) file itself, so that
it knows where each one is, and checks what a reader relies on:

* every chunk decompresses and matches its CRC; a bad chunk is skipped (its messages are
  lost: the report gives their number, from its message index where readable, and time
  span) and reading goes on with the next record;
* the message index records after each chunk list exactly that chunk's messages (Foxglove
  and rosbag2 seek with them);
* the summary agrees with the data: message counts per channel, one chunk index per chunk,
  pointing at its message indexes; the data section CRC, when written;
* the file ends with a footer and the magic.

``messages()`` yields ``(channel, schema, message)`` from the good chunks (and unchunked
messages) in file order; afterwards ``whole`` says whether the file passed every check,
``damage`` lists what failed and ``lost`` counts the messages of skipped chunks.
"""

from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path
from typing import Any, BinaryIO, Iterator

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (Channel, Chunk, ChunkIndex, DataEnd, Message, MessageIndex, Metadata,
                          Schema, Statistics)
from mcap.stream_reader import get_chunk_data_stream

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.reader import MAGIC, READ_ERRORS

_HEAD = struct.Struct("<BQ")  # opcode, record length


def _parse(cls: Any, body: bytes) -> Any:
    stream = ReadDataStream(io.BytesIO(body))
    return cls.read(stream, len(body)) if cls is Message else cls.read(stream)


class _Chunk:
    """A chunk read from the data section, held until its message indexes are checked."""

    def __init__(self, offset: int, chunk: Chunk) -> None:
        self.offset = offset
        self.chunk = chunk
        self.records: list[Any] = []
        self.expected: dict[int, list[tuple[int, int]]] = {}  # channel -> (log_time, offset)
        self.indexes: dict[int, list[tuple[int, int]]] = {}
        self.index_offsets: dict[int, int] = {}
        self.error = ""

    def open(self) -> None:
        try:
            stream, size = get_chunk_data_stream(self.chunk, validate_crc=True)
            data = stream.read(size)
        except READ_ERRORS as err:
            self.error = f"{type(err).__name__}: {err}"
            return
        pos = 0
        try:
            while pos < len(data):
                opcode, length = _HEAD.unpack_from(data, pos)
                body = data[pos + 9:pos + 9 + length]
                if len(body) < length:
                    raise EOFError("record runs past the chunk's end")
                if opcode == Opcode.MESSAGE:
                    message = _parse(Message, body)
                    self.expected.setdefault(message.channel_id, []).append((message.log_time, pos))
                    self.records.append(message)
                elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                    self.records.append(_parse(Schema if opcode == Opcode.SCHEMA else Channel, body))
                pos += 9 + length
        except READ_ERRORS as err:
            self.error = f"{type(err).__name__}: {err}"

    @property
    def count(self) -> int | str:
        """Its number of messages, as its message index says (when the chunk itself is bad)."""
        if self.expected:
            return sum(len(v) for v in self.expected.values())
        return sum(len(v) for v in self.indexes.values()) if self.indexes else "?"

    def index_error(self) -> str:
        if self.error:
            return ""
        expected = {c: sorted(v) for c, v in self.expected.items()}
        found = {c: sorted(v) for c, v in self.indexes.items() if v}
        return "" if expected == found else "its message index does not match its messages"


class Salvage:
    """Reads and checks one MCAP file; see the module docstring."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.rosbag2: dict[str, str] = {}  # the last ``rosbag2`` metadata record
        self.damage: list[str] = []
        self.lost = 0
        self.whole = False
        self._chunks: dict[int, _Chunk] = {}
        self._counts: dict[int, int] = {}
        self._summary: list[Any] = []

    @property
    def error(self) -> str:
        return "; ".join(self.damage)

    def messages(self) -> Iterator[tuple[Channel, Schema | None, Message]]:
        try:
            stream = open(self.path, "rb")  # noqa: SIM115 - closed below
        except OSError as err:
            raise RecordingError(f"cannot read {self.path}: {err.strerror or err}") from err
        with stream:
            head = stream.read(len(MAGIC))
            if not head:
                self.damage.append("empty file")
                return
            if head != MAGIC:
                raise RecordingError(f"not an MCAP file: {self.path} (starts with {head!r})")
            yield from self._records(stream)

    def _records(self, stream: BinaryIO) -> Iterator[tuple[Channel, Schema | None, Message]]:
        crc, pending, in_summary = zlib.crc32(MAGIC), None, False
        while True:
            offset = stream.tell()
            head = stream.read(9)
            if len(head) < 9:
                self.damage.append("file ends without a footer" if not head
                                   else f"cut off in a record at byte {offset}")
                break
            opcode, length = _HEAD.unpack(head)
            body = stream.read(length) if length < 1 << 40 else b""
            if len(body) < length:
                self.damage.append(f"cut off in a record at byte {offset}")
                break
            if pending is not None and opcode != Opcode.MESSAGE_INDEX:
                yield from self._finish_chunk(pending)
                pending = None
            try:
                if opcode == Opcode.FOOTER:
                    if stream.read(len(MAGIC)) != MAGIC:
                        self.damage.append("no magic after the footer")
                    break
                if opcode == Opcode.DATA_END:
                    in_summary = True
                    written = _parse(DataEnd, body).data_section_crc
                    if written and written != crc:
                        self.damage.append("data section CRC does not match")
                elif in_summary:
                    if opcode in (Opcode.STATISTICS, Opcode.CHUNK_INDEX):
                        self._summary.append(_parse(Statistics if opcode == Opcode.STATISTICS
                                                    else ChunkIndex, body))
                elif opcode == Opcode.CHUNK:
                    pending = _Chunk(offset, _parse(Chunk, body))
                    pending.open()
                elif opcode == Opcode.MESSAGE_INDEX and pending is not None:
                    index = _parse(MessageIndex, body)
                    pending.indexes[index.channel_id] = index.records
                    pending.index_offsets[index.channel_id] = offset
                elif opcode == Opcode.SCHEMA:
                    self._add(_parse(Schema, body))
                elif opcode == Opcode.CHANNEL:
                    self._add(_parse(Channel, body))
                elif opcode == Opcode.MESSAGE:
                    yield from self._yield([_parse(Message, body)])
                elif opcode == Opcode.METADATA:
                    metadata = _parse(Metadata, body)
                    if metadata.name == "rosbag2":
                        self.rosbag2 = dict(metadata.metadata)
            except READ_ERRORS as err:
                self.damage.append(f"unreadable record at byte {offset} ({type(err).__name__}: {err})")
                break
            if not in_summary:
                crc = zlib.crc32(body, zlib.crc32(head, crc))
        if pending is not None:
            yield from self._finish_chunk(pending)
        if not self.damage:
            self._check_summary()
        self.whole = not self.damage

    def _add(self, record: Any) -> None:
        if isinstance(record, Schema):
            self.schemas[record.id] = record
        else:
            self.channels[record.id] = record

    def _finish_chunk(self, chunk: _Chunk) -> Iterator[tuple[Channel, Schema | None, Message]]:
        where = f"chunk at byte {chunk.offset}"
        if chunk.error:
            span = f"{chunk.chunk.message_start_time / 1e9:.3f}..{chunk.chunk.message_end_time / 1e9:.3f} s"
            self.damage.append(f"{where} is corrupt ({chunk.error}): {chunk.count} messages of {span} lost")
            self.lost += chunk.count if isinstance(chunk.count, int) else 0
            return
        problem = chunk.index_error()
        if problem:
            self.damage.append(f"{where}: {problem}")
        self._chunks[chunk.offset] = chunk
        yield from self._yield(chunk.records)

    def _yield(self, records: list[Any]) -> Iterator[tuple[Channel, Schema | None, Message]]:
        for record in records:
            if not isinstance(record, Message):
                self._add(record)
                continue
            channel = self.channels.get(record.channel_id)
            if channel is None:
                self.damage.append(f"message on unknown channel {record.channel_id}")
                continue
            self._counts[record.channel_id] = self._counts.get(record.channel_id, 0) + 1
            yield channel, self.schemas.get(channel.schema_id), record

    def _check_summary(self) -> None:
        stats = [r for r in self._summary if isinstance(r, Statistics)]
        if not stats:
            self.damage.append("no statistics in the summary")
            return
        counts = {c: n for c, n in stats[0].channel_message_counts.items() if n}
        if counts != self._counts or stats[0].message_count != sum(self._counts.values()):
            self.damage.append("summary message counts do not match the messages")
        indexes = {r.chunk_start_offset: r for r in self._summary if isinstance(r, ChunkIndex)}
        if set(indexes) != set(self._chunks):
            self.damage.append("summary chunk indexes do not match the chunks")
            return
        for offset, index in indexes.items():
            if dict(index.message_index_offsets) != self._chunks[offset].index_offsets:
                self.damage.append(f"summary chunk index of the chunk at byte {offset} points "
                                   "at the wrong message indexes")
