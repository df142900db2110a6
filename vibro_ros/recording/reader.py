"""Reading bags back: strict (for play) and lenient (for recover).

:class:`BagReader` opens a bag directory (or one ``.mcap`` file), checks every file is a
whole MCAP (magic at both ends, a summary) and yields messages in log-time order across
files; a truncated or corrupt file is a :class:`~vibro_ros.exceptions.RecordingError` that
says so and points to ``recover``, and so is a bag whose recorder is still writing it or
stopped without finishing it (its lock file, :mod:`.lock`), or that holds ``.mcap`` files
its metadata.yaml does not list. :mod:`.scan` reads damaged files for ``recover``.
"""

from __future__ import annotations

import heapq
import os
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, Iterator

from mcap.exceptions import McapError
from mcap.reader import SeekingReader
from mcap.records import Channel

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.lock import LIVE, STALE, lock_state, unfinished_message
from vibro_ros.recording.metadata import METADATA_FILE, read_metadata
from vibro_ros.recording.qos import QosProfile, load_profiles

MAGIC = b"\x89MCAP0\r\n"
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4  # opcode, length, summary start, summary offset start, crc
# What a damaged file can raise from inside the mcap library and its decompressors.
READ_ERRORS: tuple[type[BaseException], ...] = (McapError, EOFError, ValueError, KeyError,
                                                IndexError, struct.error, RuntimeError, MemoryError)
try:
    import zstandard
    READ_ERRORS += (zstandard.ZstdError,)
except ImportError:  # pragma: no cover - zstd comes with mcap's usual install
    pass


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: CDR bytes and times in ns."""

    topic: str
    type: str
    data: bytes = field(repr=False)
    log_time: int
    publish_time: int


@dataclass
class BagTopic:
    """A topic found in the bag's files."""

    name: str
    type: str
    offered_qos_profiles: list[QosProfile]
    message_count: int = 0
    message_encoding: str = "cdr"
    type_description_hash: str = ""


def mcap_files(bag: Path) -> list[Path]:
    """The bag's storage files: from metadata.yaml, else every ``*.mcap`` in index order."""
    if bag.is_file():
        return [bag]
    if not bag.is_dir():
        raise RecordingError(f"not a bag: {bag} does not exist")
    if (bag / METADATA_FILE).is_file():
        files = [bag / f.path for f in read_metadata(bag).files]
        missing = [str(f) for f in files if not f.is_file()]
        if missing:
            raise RecordingError(f"bag {bag} lists files that are missing: {missing}")
        return files
    found = sorted(bag.glob("*.mcap"), key=lambda p: [int(t) if t.isdigit() else t
                                                     for t in re.split(r"(\d+)", p.name)])
    if not found:
        raise RecordingError(f"not a bag: {bag} has neither {METADATA_FILE} nor .mcap files")
    return found


def check_finished(bag: Path, files: list[Path]) -> None:
    """Raise unless the bag directory's recording was finished (see :mod:`.lock`)."""
    state, owner = lock_state(bag)
    if state == LIVE:
        raise RecordingError(f"bag {bag} is being recorded now ({owner}); "
                             "wait until its recorder finishes it")
    if state == STALE:
        raise RecordingError(unfinished_message(bag, owner))
    unlisted = sorted(p.name for p in bag.glob("*.mcap") if p not in files)
    if unlisted and (bag / METADATA_FILE).is_file():
        raise RecordingError(f"bag {bag} is unfinished: {METADATA_FILE} does not list {unlisted}; "
                             f"`ros2 run vibro_ros recover {bag}` restores them")


def check_mcap(path: Path, stream: BinaryIO) -> None:
    """Raise a RecordingError unless the file starts and ends with the MCAP magic."""
    size = os.fstat(stream.fileno()).st_size
    if size == 0:
        raise RecordingError(f"empty MCAP file: {path} (0 bytes: its recorder stopped before "
                             f"writing anything); `ros2 run vibro_ros recover {path.parent}` "
                             "makes it a valid file without messages")
    stream.seek(0)
    head = stream.read(len(MAGIC))
    if head != MAGIC[:len(head)] or (size >= len(MAGIC) and head != MAGIC):
        raise RecordingError(f"not an MCAP file: {path} (starts with {head!r})")
    stream.seek(max(0, size - len(MAGIC)))
    if size < 2 * len(MAGIC) + _FOOTER_SIZE or stream.read(len(MAGIC)) != MAGIC:
        raise RecordingError(f"truncated MCAP file: {path} ({size} bytes, no footer); "
                             f"`ros2 run vibro_ros recover {path.parent}` restores its complete chunks")
    stream.seek(0)


def channel_profiles(channel: Channel) -> list[QosProfile]:
    try:
        return load_profiles(channel.metadata.get("offered_qos_profiles", ""))
    except RecordingError:
        return []


class BagReader:
    """Reads a whole bag; use as a context manager or call ``close()``."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.files = mcap_files(self.path)
        if self.path.is_dir():
            check_finished(self.path, self.files)
        self._streams: list[BinaryIO] = []
        self._readers: list[SeekingReader] = []
        self.topics: dict[str, BagTopic] = {}
        self.start_time: int | None = None
        self.end_time: int | None = None
        try:
            for file in self.files:
                self._open(file)
        except BaseException:
            self.close()
            raise

    def _open(self, file: Path) -> None:
        try:
            stream = open(file, "rb")  # noqa: SIM115 - closed in close()
        except OSError as err:
            raise RecordingError(f"cannot read {file}: {err.strerror or err}") from err
        self._streams.append(stream)
        check_mcap(file, stream)
        reader = SeekingReader(stream, validate_crcs=True)
        try:
            summary = reader.get_summary()
        except READ_ERRORS as err:
            raise RecordingError(f"corrupt MCAP file: {file} (summary unreadable: {err})") from err
        if summary is None or summary.statistics is None:
            raise RecordingError(f"MCAP file {file} has no summary; `ros2 run vibro_ros recover` "
                                 "rewrites it with one")
        self._readers.append(reader)
        stats = summary.statistics
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            type_name = schema.name if schema is not None else ""
            topic = self.topics.setdefault(channel.topic, BagTopic(
                channel.topic, type_name, channel_profiles(channel), 0, channel.message_encoding,
                channel.metadata.get("topic_type_hash", "")))
            if topic.type != type_name:
                raise RecordingError(f"topic {channel.topic} has two types in {self.path}: "
                                     f"{topic.type} and {type_name}")
            topic.message_count += stats.channel_message_counts.get(cid, 0)
        if stats.message_count:
            self.start_time = min(stats.message_start_time, self.start_time or stats.message_start_time)
            self.end_time = max(stats.message_end_time, self.end_time or 0)

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics.values())

    def messages(self, start_time: int | None = None,
                 topics: list[str] | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order (from ``start_time`` [ns] on), optionally some topics only."""
        iterators = [self._iter(file, reader, start_time, topics)
                     for file, reader in zip(self.files, self._readers)]
        yield from heapq.merge(*iterators, key=lambda m: m.log_time)

    def _iter(self, file: Path, reader: SeekingReader, start_time: int | None,
              topics: list[str] | None) -> Iterator[BagMessage]:
        try:
            for schema, channel, message in reader.iter_messages(topics=topics, starting_at=start_time):
                yield BagMessage(channel.topic, schema.name if schema else "", message.data,
                                 message.log_time, message.publish_time)
        except READ_ERRORS as err:
            raise RecordingError(f"corrupt MCAP file: {file} ({type(err).__name__}: {err})") from err

    def close(self) -> None:
        for stream in self._streams:
            stream.close()
        self._streams, self._readers = [], []

    def __enter__(self) -> "BagReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def describe(path: Any) -> str:
    """A one-line summary of a bag (for logs and the command line)."""
    with BagReader(path) as bag:
        span = ((bag.end_time or 0) - (bag.start_time or 0)) / 1e9
        return (f"{bag.path}: {bag.message_count} messages, {len(bag.topics)} topics, "
                f"{span:.3f} s, {len(bag.files)} file(s)")
