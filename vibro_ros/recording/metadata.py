"""rosbag2 ``metadata.yaml`` (bag format version 9, as ROS 2 Jazzy writes it).

Field order and shapes follow rosbag2_storage's YAML converter: ``duration`` /
``starting_time`` as ``{nanoseconds}`` / ``{nanoseconds_since_epoch}``, one entry per topic
with its offered QoS profiles (a list in version 9) and type description hash, one entry
per file. The same map, without the ``rosbag2_bagfile_information`` key around it, is what
rosbag2's MCAP storage stores in each file's ``rosbag2`` metadata record
(:func:`serialize_metadata`, rosbag2_storage's ``MetadataIo::serialize_metadata``).
MCAP chunk compression is internal to the storage, so rosbag2's own
``compression_format`` / ``compression_mode`` stay empty (they mean file/message compression,
which ``ros2 bag play`` would then try to undo); the chunk compression is noted in
``custom_data``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.qos import QosProfile, load_profiles

METADATA_FILE = "metadata.yaml"
VERSION = 9
ROS_DISTRO = "jazzy"
STORAGE_ID = "mcap"
FILE_KEY = "rosbag2_bagfile_information"  # metadata.yaml's top-level key


@dataclass
class TopicInfo:
    """One recorded topic and how many messages it has in the bag."""

    name: str
    type: str
    offered_qos_profiles: list[QosProfile] = field(default_factory=list)
    type_description_hash: str = ""
    serialization_format: str = "cdr"
    message_count: int = 0


@dataclass
class FileInfo:
    """One storage file of the bag (path relative to the bag directory); times in ns."""

    path: str
    starting_time: int = 0
    duration: int = 0
    message_count: int = 0


@dataclass
class BagInfo:
    """The content of ``metadata.yaml``."""

    topics: list[TopicInfo]
    files: list[FileInfo]
    custom_data: dict[str, str] = field(default_factory=dict)
    version: int = VERSION
    storage_identifier: str = STORAGE_ID
    ros_distro: str = ROS_DISTRO

    @property
    def message_count(self) -> int:
        return sum(f.message_count for f in self.files)

    @property
    def starting_time(self) -> int:
        used = [f for f in self.files if f.message_count]
        return min((f.starting_time for f in used), default=0)

    @property
    def end_time(self) -> int:
        used = [f for f in self.files if f.message_count]
        return max((f.starting_time + f.duration for f in used), default=0)

    @property
    def duration(self) -> int:
        return self.end_time - self.starting_time

    def to_dict(self) -> dict[str, Any]:
        """The BagMetadata map as rosbag2's YAML converter encodes it (field order kept)."""
        return {
            "version": self.version,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": self.duration},
            "starting_time": {"nanoseconds_since_epoch": self.starting_time},
            "message_count": self.message_count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": t.serialization_format,
                        "offered_qos_profiles": [p.to_dict() for p in t.offered_qos_profiles],
                        "type_description_hash": t.type_description_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self.topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path for f in self.files],
            "files": [
                {
                    "path": f.path,
                    "starting_time": {"nanoseconds_since_epoch": f.starting_time},
                    "duration": {"nanoseconds": f.duration},
                    "message_count": f.message_count,
                }
                for f in self.files
            ],
            "custom_data": dict(self.custom_data),
            "ros_distro": self.ros_distro,
        }


class NewerVersionError(RecordingError):
    """metadata.yaml of a newer rosbag2 than this code knows (kept as is, never rewritten)."""


class _IndentedDumper(yaml.SafeDumper):
    """Indents block sequences inside mappings, like yaml-cpp (what rosbag2 uses)."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:
        super().increase_indent(flow, False)


def _dump(data: dict[str, Any]) -> str:
    return yaml.dump(data, Dumper=_IndentedDumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True)


def dump_metadata(info: BagInfo) -> str:
    """The text of ``metadata.yaml``: the map under ``rosbag2_bagfile_information``."""
    return _dump({FILE_KEY: info.to_dict()})


def serialize_metadata(info: BagInfo) -> str:
    """The ``serialized_metadata`` of an MCAP ``rosbag2`` record: the bare map, which rosbag2
    Jazzy's MCAP storage parses directly as a BagMetadata (a wrapped document fails there)."""
    return _dump(info.to_dict())


def write_metadata(bag_dir: Path, info: BagInfo) -> Path:
    """Write ``metadata.yaml`` atomically (a temporary file, then rename)."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_name(f"{METADATA_FILE}.{os.getpid()}.tmp")   # one of this process's own
    try:
        tmp.write_text(dump_metadata(info), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as err:
        try:
            tmp.unlink(missing_ok=True)      # (a full disk: no half file left behind)
        except OSError:
            pass
        raise RecordingError(f"cannot write {path}: {err.strerror or err}") from err
    return path


def read_metadata(bag_dir: Path) -> BagInfo:
    """Parse a bag's ``metadata.yaml`` (versions 5..9; NewerVersionError for a newer one)."""
    path = Path(bag_dir) / METADATA_FILE
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or not isinstance(data.get(FILE_KEY), dict):
            raise RecordingError(f"invalid bag metadata {path}: no {FILE_KEY} map")
        return metadata_from_dict(data[FILE_KEY], path)
    except RecordingError:
        raise
    except FileNotFoundError as err:
        raise RecordingError(f"not a bag: {path} does not exist") from err
    except OSError as err:
        raise RecordingError(f"cannot read {path}: {err.strerror or err}") from err
    except yaml.YAMLError as err:
        raise RecordingError(f"invalid bag metadata {path}: {_yaml_reason(err)}") from err


def _yaml_reason(err: yaml.YAMLError) -> str:
    """A YAML error in one line (its repr shows Mark objects, not positions)."""
    return " ".join(str(err).split())


def metadata_from_dict(info: dict[str, Any], source: object = "metadata") -> BagInfo:
    """A BagInfo from the BagMetadata map (``source`` names it in errors)."""
    try:
        version = int(info["version"])
        if version > VERSION:
            raise NewerVersionError(f"{source}: bag version {version} is newer than {VERSION}, "
                                    "which this vibro_ros reads and writes")
        topics = [
            TopicInfo(
                name=t["topic_metadata"]["name"],
                type=t["topic_metadata"]["type"],
                offered_qos_profiles=load_profiles(t["topic_metadata"].get("offered_qos_profiles", "")),
                type_description_hash=t["topic_metadata"].get("type_description_hash", ""),
                serialization_format=t["topic_metadata"].get("serialization_format", "cdr"),
                message_count=int(t["message_count"]),
            )
            for t in info.get("topics_with_message_count") or []
        ]
        files = [
            FileInfo(f["path"], int(f["starting_time"]["nanoseconds_since_epoch"]),
                     int(f["duration"]["nanoseconds"]), int(f["message_count"]))
            for f in info.get("files") or []
        ] or [FileInfo(p) for p in info.get("relative_file_paths") or []]
        return BagInfo(topics, files, {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()},
                       version, str(info["storage_identifier"]), str(info.get("ros_distro", "")))
    except NewerVersionError:
        raise
    except KeyError as err:
        raise RecordingError(f"invalid bag metadata {source}: missing field {err}") from err
    except (TypeError, ValueError, AttributeError, RecordingError) as err:
        raise RecordingError(f"invalid bag metadata {source}: {err}") from err
