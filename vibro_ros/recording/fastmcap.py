"""``mcap.writer.Writer`` with a cheaper ``add_message`` for chunked files.

The stock ``add_message`` builds a ``Message`` record object and writes its fields one
``struct.pack`` at a time (about 4 us a message); recording the sim's topics at 1 kHz
calls it 7000 times a second. :class:`FastWriter` appends the same record bytes with one
``pack`` and updates the same statistics, message index and chunk state, so the file is
byte for byte what the stock writer makes; ``add_messages`` writes one publish instant
(messages sharing their times) with one buffer write, the same bytes as one
``add_message`` each. ``test_recording_writer`` checks both against the stock writer, with
the stock method made to fail so that the fast path must have been taken.

It relies on the writer's private (name-mangled) state, so it is used only with an mcap
version it was tested with (``TESTED_MCAP``) whose writer has that state; any other version,
or ``VIBRO_ROS_STOCK_MCAP=1``, gets the stock ``add_message`` for every message (``fast``
False, :data:`FALLBACK` says why): the same bytes, at the stock writer's cost
(docs/performance.md). The upstream proposal that would retire this copy is in
docs/recording.md ("A batched add_message upstream").
"""

from __future__ import annotations

import os
import struct
from importlib import metadata
from typing import Any

from mcap.records import MessageIndex
from mcap.writer import Writer

_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, log, publish
_MESSAGE_OPCODE = 0x05
_PRIVATE = ("_Writer__statistics", "_Writer__chunk_builder", "_Writer__chunk_size",
            "_Writer__finalize_chunk")
TESTED_MCAP = ((1, 6),)        # mcap versions (major, minor) whose Writer state is used
STOCK_ENV = "VIBRO_ROS_STOCK_MCAP"   # "1": the stock add_message whatever the version


def _fallback_reason(version: str | None = None) -> str:
    """Why the stock add_message is used ('' when the fast path may be)."""
    if os.environ.get(STOCK_ENV, "") == "1":
        return f"{STOCK_ENV}=1"
    if version is None:
        try:
            version = metadata.version("mcap")
        except metadata.PackageNotFoundError:
            return "mcap's version is unknown (no package metadata)"
    try:
        tested = tuple(int(part) for part in version.split(".")[:2]) in TESTED_MCAP
    except ValueError:
        tested = False
    if not tested:
        names = ", ".join(f"{a}.{b}" for a, b in TESTED_MCAP)
        return f"mcap {version} is not a tested version ({names})"
    return ""


FALLBACK = _fallback_reason()


class FastWriter(Writer):
    """An MCAP writer whose ``add_message`` is about three times cheaper (same output)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        builder = getattr(self, "_Writer__chunk_builder", None)
        # the private state, checked at every writer: a chunk-less writer has none
        self.fast = (not FALLBACK and all(hasattr(self, name) for name in _PRIVATE)
                     and builder is not None
                     and hasattr(getattr(builder, "record_writer", None), "_buffer"))

    @property
    def statistics(self) -> Any:
        """The Statistics record being accumulated (message counts, start and end time)."""
        return getattr(self, "_Writer__statistics", None)

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0) -> None:
        if not self.fast:
            super().add_message(channel_id, log_time, data, publish_time, sequence)
            return
        stats = self._Writer__statistics  # type: ignore[attr-defined]
        if stats.message_count == 0 or log_time < stats.message_start_time:
            stats.message_start_time = log_time
        if log_time > stats.message_end_time:
            stats.message_end_time = log_time
        stats.channel_message_counts[channel_id] += 1
        stats.message_count += 1
        chunk = self._Writer__chunk_builder  # type: ignore[attr-defined]
        if chunk.num_messages == 0 or log_time < chunk.message_start_time:
            chunk.message_start_time = log_time
        if log_time > chunk.message_end_time:
            chunk.message_end_time = log_time
        index = chunk.message_indices.get(channel_id)
        if index is None:
            index = chunk.message_indices[channel_id] = MessageIndex(channel_id=channel_id, records=[])
        buffer = chunk.record_writer._buffer
        offset = buffer.tell()
        index.records.append((log_time, offset))
        chunk.num_messages += 1
        buffer.write(_MESSAGE_HEAD.pack(_MESSAGE_OPCODE, 22 + len(data), channel_id, sequence,
                                        log_time, publish_time))
        buffer.write(data)
        if buffer.tell() > self._Writer__chunk_size:  # type: ignore[attr-defined]
            self._Writer__finalize_chunk()  # type: ignore[attr-defined]

    def add_messages(self, log_time: int, publish_time: int, items: list[tuple[int, bytes]]) -> None:
        """Add ``(channel_id, data)`` messages that share their log and publish times: the same
        bytes as one ``add_message`` each (a chunk ends after the message that fills it),
        with one buffer write per chunk."""
        if not self.fast:
            for channel_id, data in items:
                super().add_message(channel_id, log_time, data, publish_time)
            return
        stats = self._Writer__statistics  # type: ignore[attr-defined]
        counts = stats.channel_message_counts
        limit = self._Writer__chunk_size  # type: ignore[attr-defined]
        pack = _MESSAGE_HEAD.pack
        start = 0
        while start < len(items):
            if stats.message_count == 0 or log_time < stats.message_start_time:
                stats.message_start_time = log_time
            if log_time > stats.message_end_time:
                stats.message_end_time = log_time
            chunk = self._Writer__chunk_builder  # type: ignore[attr-defined]
            if chunk.num_messages == 0 or log_time < chunk.message_start_time:
                chunk.message_start_time = log_time
            if log_time > chunk.message_end_time:
                chunk.message_end_time = log_time
            indices = chunk.message_indices
            buffer = chunk.record_writer._buffer
            offset = buffer.tell()
            parts = []
            end = start
            while end < len(items):
                channel_id, data = items[end]
                end += 1
                counts[channel_id] += 1
                index = indices.get(channel_id)
                if index is None:
                    index = indices[channel_id] = MessageIndex(channel_id=channel_id, records=[])
                index.records.append((log_time, offset))
                parts.append(pack(_MESSAGE_OPCODE, 22 + len(data), channel_id, 0, log_time, publish_time))
                parts.append(data)
                offset += 31 + len(data)
                if offset > limit:
                    break
            stats.message_count += end - start
            chunk.num_messages += end - start
            buffer.write(b"".join(parts))
            if offset > limit:
                self._Writer__finalize_chunk()  # type: ignore[attr-defined]
            start = end
