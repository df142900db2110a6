"""A rosbag2-compatible MCAP bag writer: a bag directory with ``<name>_<i>.mcap`` files and
``metadata.yaml``.

Each file is what rosbag2's MCAP storage writes: profile ``ros2``; one schema per type named
``pkg/msg/Type``, encoding ``ros2msg`` (see :mod:`.schema`); one channel per topic, message
encoding ``cdr``, metadata ``offered_qos_profiles`` and ``topic_type_hash``; chunked
(zstd by default), with message indexes, statistics and summary; a ``rosbag2`` metadata
record (ROS_DISTRO and the bag's metadata so far) right after opening and right before
closing each file, as rosbag2's storage writes it. Times are integer nanoseconds: ``log_time`` is when the message was received,
``publish_time`` its header (or sim) stamp.

The file is written without user-space buffering, so every finished chunk is in the
operating system once written: after a crash the file is readable up to its last
complete chunk (see :mod:`.recover`). ``flush()`` ends the current chunk early.

Lifecycle: ``open()`` -> ``add_topic()`` / ``write()`` -> ``close()`` (safe to call twice);
also a context manager. Every failure is a :class:`~vibro_ros.exceptions.RecordingError`
naming the path and the cause.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

from mcap.writer import CompressionType

from vibro_ros import __version__
from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.recording.bagfiles import Sink, prepare_directory
from vibro_ros.recording.fastmcap import FastWriter
from vibro_ros.recording.lock import BagLock
from vibro_ros.recording.metadata import (BagInfo, FileInfo, TopicInfo, serialize_metadata,
                                          write_metadata)
from vibro_ros.recording.qos import coerce_profile, dump_profiles
from vibro_ros.messages.schema import MessageDefinitions, normalize_type_name

COMPRESSIONS = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
DEFAULT_CHUNK_SIZE = 1024 * 1024  # bytes of uncompressed messages per chunk
MIN_FREE_BYTES = 16 * 1024 * 1024  # refuse to start with less free space than this
LIBRARY = f"vibro_ros {__version__}"


@dataclass
class _Topic:
    info: TopicInfo
    channel: int = 0  # channel id in the current file


@dataclass(frozen=True)
class BagOptions:
    """How a bag's files are written.

    Parameters
    ----------
    compression : chunk compression, 'zstd' (default), 'lz4' or 'none'.
    chunk_size : uncompressed bytes per chunk.
    overwrite : replace an existing bag at the path instead of refusing (never a live one).
    split_size : start a new file once the current one reaches this many bytes (0 = never).
    split_duration : start a new file once it spans this many ns of log time (0 = never).
    min_free_bytes : refuse to open with less free disk space than this.
    custom_data : extra string pairs for metadata.yaml's ``custom_data``.
    """

    compression: str = "zstd"
    chunk_size: int = DEFAULT_CHUNK_SIZE
    overwrite: bool = False
    split_size: int = 0
    split_duration: int = 0
    min_free_bytes: int = MIN_FREE_BYTES
    custom_data: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.compression not in COMPRESSIONS:
            raise ConfigError(f"compression must be one of {sorted(COMPRESSIONS)}, "
                                 f"got {self.compression!r}")
        for name in ("chunk_size", "split_size", "split_duration", "min_free_bytes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ConfigError(f"{name} must be an integer >= 0, got {value!r}")


class TopicNotAddedError(RecordingError):
    """A message for a topic that was never added to the bag: the caller's mistake, which
    leaves the bag writable (any other RecordingError while writing marks it failed)."""


class BagWriter:
    """Writes one rosbag2 MCAP bag.

    Parameters
    ----------
    path : the bag directory to create (its parent must exist).
    options : how the files are written (:class:`BagOptions`).
    definitions : where message definitions come from (default: the installed packages).
    """

    def __init__(self, path: str | os.PathLike[str], options: BagOptions = BagOptions(),
                 definitions: MessageDefinitions | None = None) -> None:
        self.path = Path(path)
        self.options = options
        self.compression = options.compression
        self.chunk_size = options.chunk_size
        self.overwrite = options.overwrite
        self.split_size = options.split_size
        self.split_duration = options.split_duration
        self.definitions = definitions or MessageDefinitions()
        self.min_free_bytes = options.min_free_bytes
        self.custom_data = {"mcap_chunk_compression": options.compression, "recorder": LIBRARY,
                            **options.custom_data}
        self._topics: dict[str, _Topic] = {}
        self._files: list[FileInfo] = []
        self._schemas: dict[str, int] = {}
        self._sink: Sink | None = None
        self._mcap: FastWriter | None = None
        self._file: FileInfo | None = None
        self._splits = bool(options.split_size or options.split_duration)
        self._bytes_closed = 0   # bytes of the files finished (or failed) so far
        self._lock = BagLock(self.path)
        self._state = "new"

    # lifecycle -----------------------------------------------------------------------
    def open(self) -> "BagWriter":
        """Create the bag directory and its first file; checks the path first."""
        if self._state != "new":
            raise RecordingError(f"bag writer for {self.path} was already opened")
        self._lock = prepare_directory(self.path, self.overwrite, self.min_free_bytes)
        self._state = "open"
        try:
            self._start_file()
        except RecordingError:
            self._lock.release(finished=False)
            shutil.rmtree(self.path, ignore_errors=True)  # nothing written yet: leave no bag behind
            self._state = "failed"
            raise
        return self

    def __enter__(self) -> "BagWriter":
        return self.open() if self._state == "new" else self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def is_open(self) -> bool:
        return self._state == "open"

    def close(self) -> BagInfo:
        """Finish the current file and write metadata.yaml (does nothing the second time)."""
        if self._state == "open":
            self._finish_file()
            self._state = "closed"
            write_metadata(self.path, self.info())
            self._lock.release(finished=True)
        return self.info()

    # topics and messages ---------------------------------------------------------------
    def add_topic(self, topic: str, type_name: object,
                  qos: Iterable[Any] | Any | None = None) -> None:
        """Declare a topic (absolute name) with its type and offered QoS profile(s) (None: none known)."""
        self._check_open()
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise RecordingError(f"topic names in a bag are absolute, got {topic!r}")
        name = normalize_type_name(type_name)
        if topic in self._topics:
            if self._topics[topic].info.type != name:
                raise RecordingError(f"topic {topic!r} was added as {self._topics[topic].info.type}, "
                                     f"not {name}")
            return
        self.definitions.schema_text(name)  # fail now for an unknown type
        if qos is None:
            profiles = []  # no publisher seen: rosbag2 records an empty list, not a guess
        elif isinstance(qos, (list, tuple)):
            profiles = [coerce_profile(q) for q in qos]
        else:
            profiles = [coerce_profile(qos)]
        info = TopicInfo(topic, name, profiles, self.definitions.type_hash(name))
        self._topics[topic] = entry = _Topic(info)
        self._register(entry)

    def has_topic(self, topic: str) -> bool:
        return topic in self._topics

    def write(self, topic: str, data: bytes, log_time: int, publish_time: int | None = None) -> None:
        """Write one message's CDR bytes; times in integer ns (publish_time defaults to log_time)."""
        entry = self._topics.get(topic)
        mcap = self._mcap
        if entry is None or mcap is None:
            self._check_open()
            raise TopicNotAddedError(f"topic {topic!r} was not added to bag {self.path}")
        if self._splits and self._split_due(log_time):
            self._split()
            mcap = self._mcap
            assert mcap is not None
        try:
            mcap.add_message(entry.channel, log_time, data,
                             log_time if publish_time is None else publish_time)
        except RecordingError:
            self._fail()
            raise
        entry.info.message_count += 1

    def write_many(self, items: Iterable[tuple[str, bytes, int, int]]) -> None:
        """Write ``(topic, data, log_time, publish_time)`` tuples (same as repeated ``write``)."""
        if self._splits:
            for item in items:
                self.write(*item)
            return
        topics, mcap = self._topics, self._mcap
        if mcap is None:
            self._check_open()
        add = mcap.add_message  # type: ignore[union-attr]
        try:
            for topic, data, log_time, publish_time in items:
                entry = topics.get(topic)
                if entry is None:
                    raise TopicNotAddedError(f"topic {topic!r} was not added to bag {self.path}")
                add(entry.channel, log_time, data, publish_time)
                entry.info.message_count += 1
        except TopicNotAddedError:
            raise                 # the caller's mistake: the bag itself is still good
        except RecordingError:
            self._fail()
            raise

    def write_instant(self, log_time: int, publish_time: int, pairs: list[tuple[str, bytes]]) -> None:
        """Write ``(topic, data)`` pairs that share their times (one publish instant of the sim)."""
        mcap = self._mcap
        if self._splits or mcap is None:
            self.write_many([(topic, data, log_time, publish_time) for topic, data in pairs])
            return
        topics = self._topics
        entries = [topics.get(topic) for topic, _ in pairs]
        if None in entries:
            missing = [t for (t, _), e in zip(pairs, entries) if e is None]
            raise TopicNotAddedError(f"topics {missing} were not added to bag {self.path}")
        try:
            mcap.add_messages(log_time, publish_time, [(e.channel, d) for e, (_, d) in zip(entries, pairs)])
        except RecordingError:
            self._fail()
            raise
        for entry in entries:
            entry.info.message_count += 1  # type: ignore[union-attr]

    def flush(self) -> None:
        """End the current chunk so that everything written so far is in the file."""
        if self._mcap is not None:
            try:
                self._mcap.flush()
            except RecordingError:
                self._fail()
                raise

    # state ---------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        return sum(t.info.message_count for t in self._topics.values())

    @property
    def bytes_written(self) -> int:
        """Bytes written into the bag's files so far (all files, the open one included)."""
        sink = self._sink
        return self._bytes_closed + (sink.size if sink is not None else 0)

    def counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {name: t.info.message_count for name, t in self._topics.items()}

    def info(self) -> BagInfo:
        """What metadata.yaml says (or will say) about the bag."""
        self._update_file_info()
        return BagInfo([t.info for t in self._topics.values()], list(self._files),
                       dict(self.custom_data))

    # internals -----------------------------------------------------------------------
    def _check_open(self) -> None:
        if self._state != "open":
            raise RecordingError(f"bag {self.path} is {self._state}, not open for writing")

    def _fail(self) -> None:
        """After a write error: close the file, keep what is on disk (``recover`` restores it)."""
        if self._sink is not None:
            self._bytes_closed += self._sink.size
            self._sink.close()
        self._sink = self._mcap = None
        self._state = "failed"
        self._lock.release(finished=False)  # the lock file stays: the bag needs `recover`

    def _update_file_info(self) -> None:
        """Copy the current file's message count and time span from the MCAP statistics."""
        stats = self._mcap.statistics if self._mcap is not None else None
        if stats is not None and self._file is not None:
            count = stats.message_count
            self._file.message_count = count
            self._file.starting_time = stats.message_start_time if count else 0
            self._file.duration = stats.message_end_time - stats.message_start_time if count else 0

    def _split_due(self, log_time: int) -> bool:
        stats = self._mcap.statistics if self._mcap is not None else None
        if stats is None or stats.message_count == 0:
            return False
        return bool((self.split_size and self._sink is not None and self._sink.size >= self.split_size)
                    or (self.split_duration
                        and log_time - stats.message_start_time >= self.split_duration))

    def _start_file(self) -> None:
        name = f"{self.path.name}_{len(self._files)}.mcap"
        self._sink = Sink(self.path / name)
        self._file = FileInfo(name)
        self._files.append(self._file)
        self._schemas = {}
        self._mcap = FastWriter(self._sink, chunk_size=self.chunk_size,
                                compression=COMPRESSIONS[self.compression])
        try:
            self._mcap.start(profile="ros2", library=LIBRARY)
            for entry in self._topics.values():
                self._register(entry)
            self._write_rosbag2_record()  # as rosbag2 does, right after opening a file
        except RecordingError:
            self._fail()
            raise

    def _register(self, entry: _Topic) -> None:
        assert self._mcap is not None
        info = entry.info
        if info.type not in self._schemas:
            text = self.definitions.schema_text(info.type).encode("utf-8")
            self._schemas[info.type] = self._mcap.register_schema(info.type, "ros2msg", text)
        entry.channel = self._mcap.register_channel(
            info.name, "cdr", self._schemas[info.type],
            {"offered_qos_profiles": dump_profiles(info.offered_qos_profiles),
             "topic_type_hash": info.type_description_hash})

    def _finish_file(self) -> None:
        if self._mcap is None or self._sink is None:
            return
        try:
            self._write_rosbag2_record()  # and again right before closing it
            self._mcap.finish()
        except RecordingError:
            self._fail()
            raise
        self._bytes_closed += self._sink.size
        self._sink.close()
        self._sink = self._mcap = None

    def _write_rosbag2_record(self) -> None:
        """The ``rosbag2`` metadata record of rosbag2's MCAP storage (``update_metadata``):
        ROS_DISTRO and the bag's metadata so far, serialized as a bare BagMetadata map."""
        assert self._mcap is not None
        info = self.info()
        self._mcap.add_metadata("rosbag2", {"ROS_DISTRO": info.ros_distro,
                                            "serialized_metadata": serialize_metadata(info)})

    def _split(self) -> None:
        self._finish_file()
        write_metadata(self.path, self.info())
        self._start_file()
