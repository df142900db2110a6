"""``ros2 run vibro_ros recover BAG``: make a bag whole again after its recorder was killed.

A recorder killed with SIGKILL (or a full disk, or a power cut) leaves its last ``.mcap``
file without a summary and footer, the bag without an up-to-date ``metadata.yaml`` and its
lock file in place (:mod:`.lock`). This command checks every file record by record
(:mod:`.scan`: chunk CRCs, message indexes, summary) and rewrites each damaged one as a
valid MCAP file from everything good in it (same schemas, channels, channel metadata and
message times; a corrupt chunk is skipped and reported with the messages it held), then
writes ``metadata.yaml`` from what the files now hold, keeping the bag's ``custom_data``.
A bag that is whole is left exactly as it is; a bag being recorded, or whose metadata.yaml
is of a newer rosbag2, is refused. ``mcap recover`` (the Go CLI) does the file part as
well; this command also restores the rosbag2 metadata.

A run holds the bag's lock (:mod:`.lock`, marked ``recovering``) from its first look to its
last write, so a recorder, a player or a second recover of the same bag is refused while it
works; each damaged file is rewritten into a temporary file of the run's own and only then
replaces the original. Exit status: 0 done (or nothing to do); 1 the bag could not be written
(a full disk, a read-only filesystem: the bag is as it was, every file whole or untouched);
2 a refusal (not a bag, being recorded or recovered now, a newer rosbag2's metadata).
"""

from __future__ import annotations

import errno
import os
import secrets
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import yaml

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.fastmcap import FastWriter
from vibro_ros.recording.lock import (FREE, LIVE, RECOVERING, STALE, BagBusyError, BagLock,
                                     lock_state)
from vibro_ros.recording.metadata import (METADATA_FILE, BagInfo, FileInfo, NewerVersionError,
                                          TopicInfo, read_metadata, serialize_metadata,
                                          write_metadata)
from vibro_ros.recording.reader import BagReader, channel_profiles, mcap_files
from vibro_ros.recording.scan import Salvage
from vibro_ros.recording.bagfiles import Sink
from vibro_ros.recording.writer import COMPRESSIONS, LIBRARY


class RecoverWriteError(RecordingError):
    """The bag could not be written (full disk, read-only filesystem): exit status 1."""


TEMP_SUFFIX = ".recovering"


@dataclass
class FileReport:
    """What recovery did with one file."""

    path: Path
    messages: int
    rewritten: bool
    reason: str = ""  # why the file needed rewriting
    lost: int = 0     # messages in chunks that could not be read


@dataclass
class Recovery:
    """What recovery did with a bag."""

    files: list[FileReport]
    metadata_written: bool

    @property
    def messages(self) -> int:
        return sum(r.messages for r in self.files)


def check(path: Path) -> Salvage:
    """Read a whole file through :class:`Salvage` (``whole``, ``damage``, ``rosbag2`` set)."""
    salvage = Salvage(path)
    for _ in salvage.messages():
        pass
    return salvage


def rewrite(path: Path, compression: str = "zstd", bag: BagInfo | None = None) -> FileReport:
    """Rewrite one damaged MCAP file in place from its good part; ``bag`` is the metadata of
    the files before it, for the file's ``rosbag2`` record."""
    salvage = Salvage(path)
    # a name of this run's own: two runs (or a killed one's leftover) never share it
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(4)}{TEMP_SUFFIX}")
    try:
        sink = Sink(tmp, hint=False)
    except RecordingError as err:
        raise RecoverWriteError(f"cannot write the recovered copy of {path.name}: "
                                f"{_cause(err)}; the bag is unchanged") from err
    bag = bag or BagInfo([], [])
    try:
        writer = FastWriter(sink, compression=COMPRESSIONS[compression])
        writer.start(profile="ros2", library=LIBRARY)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        topics: dict[int, TopicInfo] = {}

        def register(channel, schema) -> None:
            if schema is not None and schema.id not in schema_ids:
                schema_ids[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                               schema.data)
            channel_ids[channel.id] = writer.register_channel(
                channel.topic, channel.message_encoding,
                schema_ids.get(channel.schema_id, 0), dict(channel.metadata))
            topics[channel.id] = _topic_info(channel, schema)

        count = 0
        for channel, schema, message in salvage.messages():
            if channel.id not in channel_ids:
                register(channel, schema)
            writer.add_message(channel_ids[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
            topics[channel.id].message_count += 1
            count += 1
        for channel in salvage.channels.values():  # topics that got no complete chunk
            if channel.id not in channel_ids:
                register(channel, salvage.schemas.get(channel.schema_id))
        stats = writer.statistics
        file = FileInfo(path.name, stats.message_start_time if count else 0,
                        stats.message_end_time - stats.message_start_time if count else 0, count)
        info = _merge(bag, file, list(topics.values()))
        writer.add_metadata("rosbag2", {"ROS_DISTRO": info.ros_distro,
                                        "serialized_metadata": serialize_metadata(info)})
        writer.finish()
    except BaseException as err:
        sink.close()
        tmp.unlink(missing_ok=True)
        if isinstance(err, RecordingError) and not isinstance(err, RecoverWriteError):
            raise RecoverWriteError(f"cannot write the recovered copy of {path.name}: "
                                    f"{_cause(err)}; {path.name} is unchanged") from err
        raise
    sink.close()
    try:
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        raise RecoverWriteError(f"cannot replace {path}: {err.strerror or err}; it is "
                                "unchanged") from err
    return FileReport(path, count, True, salvage.error or "file ended without a summary", salvage.lost)


def _cause(err: BaseException) -> str:
    """The operating system's words for a write error (``No space left on device``)."""
    cause = err.__cause__ if isinstance(err.__cause__, OSError) else err
    return (cause.strerror or str(cause)) if isinstance(cause, OSError) else str(err)


def _topic_info(channel, schema) -> TopicInfo:
    return TopicInfo(channel.topic, schema.name if schema is not None else "", channel_profiles(channel),
                     channel.metadata.get("topic_type_hash", ""), channel.message_encoding)


def _merge(bag: BagInfo, file: FileInfo, topics: list[TopicInfo]) -> BagInfo:
    """``bag`` with one more file and its topics' counts added."""
    merged = {t.name: TopicInfo(t.name, t.type, t.offered_qos_profiles, t.type_description_hash,
                                t.serialization_format, t.message_count) for t in bag.topics}
    for topic in topics:
        entry = merged.setdefault(topic.name, TopicInfo(
            topic.name, topic.type, topic.offered_qos_profiles, topic.type_description_hash,
            topic.serialization_format))
        entry.message_count += topic.message_count
    return BagInfo(list(merged.values()), [*bag.files, file], dict(bag.custom_data))


def file_info(path: Path) -> tuple[FileInfo, list[TopicInfo]]:
    """A whole file's entry in metadata.yaml and its topics with their counts."""
    with BagReader(path) as reader:
        info = FileInfo(path.name, reader.start_time or 0,
                        (reader.end_time or 0) - (reader.start_time or 0), reader.message_count)
        topics = [TopicInfo(name, t.type, t.offered_qos_profiles, t.type_description_hash,
                            t.message_encoding, t.message_count) for name, t in reader.topics.items()]
    return info, topics


def _old_custom_data(path: Path, salvages: list[Salvage]) -> dict[str, str]:
    """custom_data of the bag: from metadata.yaml, else from the files' rosbag2 records."""
    try:
        return dict(read_metadata(path).custom_data)
    except NewerVersionError:
        raise
    except RecordingError:
        pass
    for salvage in reversed(salvages):
        try:
            data = yaml.safe_load(salvage.rosbag2.get("serialized_metadata", "")) or {}
            return {str(k): str(v) for k, v in (data.get("custom_data") or {}).items()}
        except (yaml.YAMLError, AttributeError):
            continue
    return {}


def _metadata_matches(path: Path, info: BagInfo) -> bool:
    try:
        old = read_metadata(path)
    except NewerVersionError:
        raise
    except RecordingError:
        return False
    return ([(f.path, f.message_count, f.starting_time, f.duration) for f in old.files]
            == [(f.path, f.message_count, f.starting_time, f.duration) for f in info.files]
            and {t.name: t.message_count for t in old.topics} == {t.name: t.message_count for t in info.topics})


def _bag_files(path: Path) -> list[Path]:
    """The bag's files: those metadata.yaml lists (when readable), then any other *.mcap."""
    try:
        files = mcap_files(path) if (path / METADATA_FILE).exists() else []
    except NewerVersionError:
        raise
    except RecordingError:
        files = []
    extra = [f for f in sorted(path.glob("*.mcap")) if f not in files]
    return files + extra if (files or extra) else mcap_files(path)


def recover(bag: str | os.PathLike[str], compression: str = "zstd") -> Recovery:
    """Recover every file of a bag directory; rewrite metadata.yaml unless it is right."""
    path = Path(bag)
    if not path.is_dir():
        raise RecordingError(f"not a bag directory: {path}")
    state, _ = lock_state(path)
    if state == LIVE:
        raise BagBusyError(lock_state_message(path))
    held = BagLock(path, RECOVERING)
    try:
        held.acquire()
    except BagBusyError:
        raise
    except RecordingError as err:
        if _read_only(path):      # nothing can change here: say whether something must
            return _check_only(path, state)
        raise RecoverWriteError(f"cannot lock {path}: {_cause(err)}") from err
    finished = False
    try:
        result = _recover_locked(path, state, compression)
        finished = True
        return result
    finally:
        # the lock file goes once the bag is whole; a bag that was unfinished stays so
        held.release(finished=finished or state == FREE)


def lock_state_message(path: Path) -> str:
    state, owner = lock_state(path)
    doing = "being recovered now" if owner.endswith(RECOVERING) else "being recorded now"
    return f"bag {path} is {doing} ({owner}); not recovering it"


def _read_only(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY) or not os.access(path, os.W_OK)
    except OSError:
        return False


def _check_only(path: Path, state: str) -> Recovery:
    """Recovery on a filesystem that cannot be written: the report if the bag is whole,
    else RecoverWriteError saying what would have to be rewritten."""
    files = _bag_files(path)
    reports, info = [], BagInfo([], [])
    for file in files:
        if not check(file).whole:
            raise RecoverWriteError(f"{file.name} needs rewriting but {path} is on a read-only "
                                    f"filesystem ({os.strerror(errno.EROFS)}); copy the bag "
                                    "to a writable place and recover the copy")
        entry, topics = file_info(file)
        reports.append(FileReport(file, entry.message_count, False))
        info = _merge(info, entry, topics)
    if state == STALE or not _metadata_matches(path, info):
        raise RecoverWriteError(f"{METADATA_FILE} of {path} needs rewriting but the "
                                f"filesystem is read-only ({os.strerror(errno.EROFS)})")
    return Recovery(reports, False)


def _recover_locked(path: Path, lock: str, compression: str) -> Recovery:
    """:func:`recover` with the bag's lock held (``lock``: its state before)."""
    for leftover in path.glob(f"*{TEMP_SUFFIX}"):   # of a killed run: the lock is ours now
        leftover.unlink(missing_ok=True)
    try:
        files = _bag_files(path)
    except NewerVersionError as err:
        raise RecordingError(f"{err}; not touching this bag") from err
    reports, salvages = [], []
    info = BagInfo([], [])
    for file in files:
        salvage = check(file)
        salvages.append(salvage)
        if salvage.whole:
            entry, topics = file_info(file)
            reports.append(FileReport(file, entry.message_count, False))
        else:
            reports.append(rewrite(file, compression, info))
            entry, topics = file_info(file)
        info = _merge(info, entry, topics)
    if all(not r.rewritten for r in reports) and lock != STALE and _metadata_matches(path, info):
        return Recovery(reports, False)  # whole: metadata.yaml and its custom_data stay as they are
    custom = _old_custom_data(path, salvages)
    try:
        write_metadata(path, BagInfo(info.topics, info.files, {**custom, "recovered_by": LIBRARY}))
    except RecordingError as err:
        raise RecoverWriteError(f"{err}; the files are whole, run recover again once "
                                "there is room") from err
    return Recovery(reports, True)


def main(args: Sequence[str] | None = None) -> int:
    parser = ToolParser(prog=program_name("recover"), description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="bag directory")
    parser.add_argument("--compression", choices=sorted(COMPRESSIONS), default="zstd",
                        help="chunk compression of rewritten files")
    options = parser.parse_args(sys.argv[1:] if args is None else list(args))
    try:
        result = recover(options.bag, options.compression)
    except RecoverWriteError as err:
        print(f"recover: {err}", file=sys.stderr)
        return 1
    except RecordingError as err:
        print(f"recover: {err}", file=sys.stderr)
        return 2
    except OSError as err:   # reading the bag failed (an I/O error of the disk)
        print(f"recover: cannot read {options.bag}: {err.strerror or err}", file=sys.stderr)
        return 1
    for report in result.files:
        if report.rewritten:
            lost = f"; {report.lost} messages lost" if report.lost else ""
            print(f"{report.path.name}: {report.messages} messages kept, rewritten ({report.reason}){lost}")
        else:
            print(f"{report.path.name}: {report.messages} messages, whole, kept")
    if result.metadata_written:
        print(f"{options.bag}: {result.messages} messages, {METADATA_FILE} written")
    else:
        print(f"{options.bag}: {result.messages} messages; the bag is whole, nothing changed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
