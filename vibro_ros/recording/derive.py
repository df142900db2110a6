"""Data derived from recorded CDR bytes: /tf from odometry, and message stamps.

Both work on the serialized message, so the in-process recorder and the record node (which
receives raw DDS payloads) share them, and neither needs tf2_msgs installed.
"""

from __future__ import annotations

import struct
from typing import Callable

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.qos import QosProfile
from vibro_ros.recording.schema import MessageDefinitions, normalize_type_name

ODOMETRY = "nav_msgs/msg/Odometry"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TF_TOPIC = "/tf"
# What tf2_ros' TransformBroadcaster offers.
TF_QOS = QosProfile(depth=100)

_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_HEADER_TYPES = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")


def _string_end(data: bytes, offset: int, what: str) -> int:
    """Offset just past the CDR string at ``offset`` (absolute index into ``data``)."""
    if len(data) < offset + 4:
        raise RecordingError(f"odometry CDR ends inside {what} (length {len(data)})")
    (size,) = _U32.unpack_from(data, offset)
    end = offset + 4 + size
    if size == 0 or end > len(data):
        raise RecordingError(f"odometry CDR has a bad {what} length {size}")
    return end


def tf_from_odometry(data: bytes) -> bytes:
    """The CDR of a ``tf2_msgs/msg/TFMessage`` with one transform equal to an odometry's pose.

    ``header`` (stamp, frame_id) and ``child_frame_id`` are copied; translation and
    rotation are the pose's position and orientation. Offsets are absolute indexes into
    the message; CDR alignment counts from just after the 4-byte encapsulation header.
    """
    if len(data) < 16 or data[:2] != b"\x00\x01":
        raise RecordingError(f"not little-endian CDR: {bytes(data[:4])!r}")
    frame_end = _string_end(data, 12, "header.frame_id")
    child = frame_end + (-(frame_end - 4) & 3)
    child_end = _string_end(data, child, "child_frame_id")
    pose = child_end + (-(child_end - 4) & 7)
    if len(data) < pose + 56:
        raise RecordingError(f"odometry CDR too short for its pose (length {len(data)})")
    out = bytearray(b"\x00\x01\x00\x00")
    out += _U32.pack(1)                      # transforms: one element
    out += data[4:frame_end]                 # header.stamp, header.frame_id
    out += bytes(-(len(out) - 4) & 3)
    out += data[child:child_end]             # child_frame_id
    out += bytes(-(len(out) - 4) & 7)
    out += data[pose:pose + 56]              # position -> translation, orientation -> rotation
    return bytes(out)


def stamp_reader(definitions: MessageDefinitions,
                 type_name: object) -> Callable[[bytes], int | None] | None:
    """A function giving a message's stamp (ns) from its CDR, or None if the type has none.

    The function returns None where a message carries no stamp. A type is stamped when
    its first field is a ``std_msgs/Header`` or a ``builtin_interfaces/Time``
    (``rosgraph_msgs/Clock``); for ``TFMessage`` the first transform's stamp is used.
    """
    name = normalize_type_name(type_name)
    fields = definitions.fields(name)
    if not fields:
        return None
    first = fields[0]
    if first.array == "" and first.type in _HEADER_TYPES:
        def read(data: bytes) -> int | None:
            sec, nanosec = _STAMP.unpack_from(data, 4)
            return sec * 1_000_000_000 + nanosec
        return read
    if name == TF_MESSAGE:
        def read_tf(data: bytes) -> int | None:
            if len(data) < 16 or _U32.unpack_from(data, 4)[0] == 0:
                return None
            sec, nanosec = _STAMP.unpack_from(data, 8)
            return sec * 1_000_000_000 + nanosec
        return read_tf
    return None
