"""``ros2 run vibro_ros recover BAG``: make a bag whole again after its recorder was killed.

A recorder killed with SIGKILL (or a full disk, or a power cut) leaves its last ``.mcap``
file without a summary and footer, and the bag without ``metadata.yaml``. Every chunk the
recorder finished is in the file; this command reads each file up to its first damaged
record, rewrites the damaged ones as valid MCAP files (same schemas, channels, channel
metadata and message times; a file that is already whole is left alone) and writes
``metadata.yaml`` from what the files now hold. ``mcap recover`` (the Go CLI) does the file
part as well; this command also restores the rosbag2 metadata.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from mcap.writer import Writer

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.metadata import METADATA_FILE, BagInfo, FileInfo, TopicInfo, write_metadata
from vibro_ros.recording.reader import BagReader, Salvage, mcap_files
from vibro_ros.recording.writer import COMPRESSIONS, LIBRARY, _Sink


@dataclass
class FileReport:
    """What recovery did with one file."""

    path: Path
    messages: int
    rewritten: bool
    reason: str = ""  # why the file needed rewriting


def _is_whole(path: Path) -> bool:
    try:
        with BagReader(path):
            return True
    except RecordingError:
        return False


def rewrite(path: Path, compression: str = "zstd") -> FileReport:
    """Rewrite one damaged MCAP file in place from its readable part."""
    salvage = Salvage(path)
    tmp = path.with_name(path.name + ".recovering")
    if tmp.exists():
        tmp.unlink()
    sink = _Sink(tmp)
    try:
        writer = Writer(sink, compression=COMPRESSIONS[compression])
        writer.start(profile="ros2", library=LIBRARY)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}

        def register(channel, schema) -> None:
            if schema is not None and schema.id not in schema_ids:
                schema_ids[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                               schema.data)
            channel_ids[channel.id] = writer.register_channel(
                channel.topic, channel.message_encoding,
                schema_ids.get(channel.schema_id, 0), dict(channel.metadata))

        count = 0
        for channel, schema, message in salvage.messages():
            if channel.id not in channel_ids:
                register(channel, schema)
            writer.add_message(channel_ids[channel.id], message.log_time, message.data,
                               message.publish_time, message.sequence)
            count += 1
        for channel in salvage.channels.values():  # topics that got no complete chunk
            if channel.id not in channel_ids:
                register(channel, salvage.schemas.get(channel.schema_id))
        writer.finish()
    except BaseException:
        sink.close()
        tmp.unlink(missing_ok=True)
        raise
    sink.close()
    os.replace(tmp, path)
    return FileReport(path, count, True, salvage.error or "file ended without a summary")


def bag_info_from_files(bag: Path, files: list[Path]) -> BagInfo:
    """metadata.yaml content computed from whole MCAP files."""
    topics: dict[str, TopicInfo] = {}
    infos: list[FileInfo] = []
    for file in files:
        with BagReader(file) as reader:
            info = FileInfo(file.name, reader.start_time or 0,
                            (reader.end_time or 0) - (reader.start_time or 0), reader.message_count)
            infos.append(info)
            for name, topic in reader.topics.items():
                entry = topics.setdefault(name, TopicInfo(
                    name, topic.type, topic.offered_qos_profiles, topic.type_description_hash,
                    topic.message_encoding))
                entry.message_count += topic.message_count
    return BagInfo(list(topics.values()), infos, {"recovered_by": LIBRARY})


def recover(bag: str | os.PathLike[str], compression: str = "zstd") -> list[FileReport]:
    """Recover every file of a bag directory and rewrite its metadata.yaml."""
    path = Path(bag)
    if not path.is_dir():
        raise RecordingError(f"not a bag directory: {path}")
    if (path / METADATA_FILE).exists():
        try:
            files = mcap_files(path)
        except RecordingError:
            files = []
        extra = [f for f in sorted(path.glob("*.mcap")) if f not in files]
        files += extra
    else:
        files = mcap_files(path)
    reports = []
    for file in files:
        if _is_whole(file):
            with BagReader(file) as reader:
                reports.append(FileReport(file, reader.message_count, False))
        else:
            reports.append(rewrite(file, compression))
    write_metadata(path, bag_info_from_files(path, files))
    return reports


def main(args: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="ros2 run vibro_ros recover", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="bag directory")
    parser.add_argument("--compression", choices=sorted(COMPRESSIONS), default="zstd",
                        help="chunk compression of rewritten files")
    options = parser.parse_args(sys.argv[1:] if args is None else list(args))
    try:
        reports = recover(options.bag, options.compression)
    except RecordingError as err:
        print(f"recover: {err}", file=sys.stderr)
        return 2
    for report in reports:
        action = f"rewritten ({report.reason})" if report.rewritten else "whole, kept"
        print(f"{report.path.name}: {report.messages} messages, {action}")
    print(f"{options.bag}: {sum(r.messages for r in reports)} messages, {METADATA_FILE} written")
    return 0


if __name__ == "__main__":
    sys.exit(main())
