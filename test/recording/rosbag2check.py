"""The ``rosbag2`` metadata record read the way rosbag2 Jazzy's MCAP storage reads it.

rosbag2_storage_mcap takes the last ``rosbag2`` record of a file (through the summary's
metadata index) and hands its ``serialized_metadata`` to ``MetadataIo::deserialize_metadata``:
``YAML::Load(text).as<BagMetadata>()``, i.e. the text itself must be the BagMetadata map.
:func:`decode_bag_metadata` follows rosbag2_storage's yaml.hpp decoders field by field
(version-dependent fields, yaml-cpp's conversions: a missing key or a wrong kind of node is
an error, as ``as<T>()`` throws), so a shape rosbag2 rejects fails here too.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from mcap.reader import make_reader


class Rosbag2Rejects(Exception):
    """What yaml-cpp's ``as<T>()`` would throw (InvalidNode / TypedBadConversion)."""


def _key(node: Any, key: str) -> Any:
    if not isinstance(node, dict) or key not in node:
        raise Rosbag2Rejects(f'invalid node; first invalid key: "{key}"')
    return node[key]


def _string(node: Any, key: str) -> str:
    value = _key(node, key)
    if value is None or isinstance(value, (dict, list)):  # as<std::string> wants a scalar
        raise Rosbag2Rejects(f"bad conversion: {key} = {value!r} is not a scalar")
    return str(value)


def _uint(node: Any, key: str) -> int:
    value = _key(node, key)
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise Rosbag2Rejects(f"bad conversion: {key} = {value!r} is not a uint64")
    return value


def _seq(node: Any, key: str) -> list:
    value = _key(node, key)
    if not isinstance(value, list):
        raise Rosbag2Rejects(f"bad conversion: {key} is not a sequence")
    return value


def _qos(node: Any) -> dict[str, Any]:
    for key in ("history", "depth", "reliability", "durability", "deadline", "lifespan",
                "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"):
        _key(node, key)
    for key in ("deadline", "lifespan", "liveliness_lease_duration"):
        _uint(node[key], "sec"), _uint(node[key], "nsec")
    return node


def _topic(node: Any, version: int) -> dict[str, Any]:
    out = {"name": _string(node, "name"), "type": _string(node, "type"),
           "serialization_format": _string(node, "serialization_format")}
    if version >= 9:
        out["offered_qos_profiles"] = [_qos(q) for q in _seq(node, "offered_qos_profiles")]
    elif version >= 4:
        out["offered_qos_profiles"] = _string(node, "offered_qos_profiles")
    if version >= 7:
        out["type_description_hash"] = _string(node, "type_description_hash")
    return out


def decode_bag_metadata(text: str) -> dict[str, Any]:
    """``YAML::Load(text).as<BagMetadata>()`` of rosbag2_storage (Jazzy), as a dict."""
    node = yaml.safe_load(text)
    version = int(_string(node, "version"))
    out: dict[str, Any] = {
        "version": version,
        "storage_identifier": _string(node, "storage_identifier"),
        "relative_file_paths": [str(p) for p in _seq(node, "relative_file_paths")],
        "duration": _uint(_key(node, "duration"), "nanoseconds"),
        "starting_time": _uint(_key(node, "starting_time"), "nanoseconds_since_epoch"),
        "message_count": _uint(node, "message_count"),
        "topics": [{"topic_metadata": _topic(_key(t, "topic_metadata"), version),
                    "message_count": _uint(t, "message_count")}
                   for t in _seq(node, "topics_with_message_count")],
    }
    if version >= 3:
        out["compression_format"] = _string(node, "compression_format")
        out["compression_mode"] = _string(node, "compression_mode")
    if version >= 5:
        out["files"] = [{"path": _string(f, "path"),
                         "starting_time": _uint(_key(f, "starting_time"), "nanoseconds_since_epoch"),
                         "duration": _uint(_key(f, "duration"), "nanoseconds"),
                         "message_count": _uint(f, "message_count")}
                        for f in _seq(node, "files")]
    if version >= 6:
        custom = _key(node, "custom_data")
        if not isinstance(custom, dict):  # as<std::unordered_map<string, string>> wants a map
            raise Rosbag2Rejects(f"bad conversion: custom_data = {custom!r} is not a map")
        out["custom_data"] = {str(k): str(v) for k, v in custom.items()}
    if version >= 8:
        out["ros_distro"] = _string(node, "ros_distro")
    return out


def rosbag2_records(path: Path) -> list[dict[str, str]]:
    """Every ``rosbag2`` metadata record of an MCAP file, in file order (via the summary index)."""
    with open(path, "rb") as stream:
        return [dict(m.metadata) for m in make_reader(stream).iter_metadata() if m.name == "rosbag2"]


def rosbag2_file_metadata(path: Path) -> dict[str, Any]:
    """What rosbag2's MCAP storage gets from a file: the last record, decoded."""
    records = rosbag2_records(path)
    if not records:
        raise Rosbag2Rejects(f"{path}: no rosbag2 metadata record")
    last = records[-1]
    decoded = decode_bag_metadata(last["serialized_metadata"])
    decoded["ROS_DISTRO"] = last["ROS_DISTRO"]
    return decoded
