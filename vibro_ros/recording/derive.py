"""Data derived from recorded CDR bytes: /tf from odometry, and message stamps.

Both work on the serialized message, so the in-process recorder and the record node (which
receives raw DDS payloads) share them, and neither needs tf2_msgs installed. The record node
takes whatever bytes a publisher sends: anything that cannot be read here (truncated CDR such
as the four bytes ``00 01 00 00``) raises :class:`MalformedMessage`, never another error, so
the caller records the bytes as they came and counts them.
"""

from __future__ import annotations

import struct
from typing import Callable

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.qos import QosProfile
from vibro_ros.messages.schema import MessageDefinitions, normalize_type_name

ODOMETRY = "nav_msgs/msg/Odometry"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
TF_TOPIC = "/tf"
# What tf2_ros' TransformBroadcaster offers.
TF_QOS = QosProfile(depth=100)

_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_STAMP_BE = struct.Struct(">iI")
_HEADER_TYPES = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")
_LITTLE, _BIG = b"\x00\x01", b"\x00\x00"   # CDR encapsulation identifiers


class MalformedMessage(RecordingError):
    """The bytes are no serialization of their topic's type (as far as read here)."""


def _stamp_at(data: bytes, offset: int) -> int:
    """sec * 1e9 + nanosec of the builtin_interfaces/Time at ``offset`` (absolute)."""
    head = bytes(data[:2])
    if len(data) < offset + 8 or head not in (_LITTLE, _BIG):
        raise MalformedMessage(f"{len(data)} bytes starting {bytes(data[:4]).hex(' ')} hold "
                               "no CDR stamp")
    sec, nanosec = (_STAMP if head == _LITTLE else _STAMP_BE).unpack_from(data, offset)
    return sec * 1_000_000_000 + nanosec


def _string_end(data: bytes, offset: int, what: str) -> int:
    """Offset just past the CDR string at ``offset`` (absolute index into ``data``)."""
    if len(data) < offset + 4:
        raise MalformedMessage(f"odometry CDR ends inside {what} (length {len(data)})")
    (size,) = _U32.unpack_from(data, offset)
    end = offset + 4 + size
    if size == 0 or end > len(data):
        raise MalformedMessage(f"odometry CDR has a bad {what} length {size}")
    return end


def tf_from_odometry(data: bytes) -> bytes:
    """The CDR of a ``tf2_msgs/msg/TFMessage`` with one transform equal to an odometry's pose.

    ``header`` (stamp, frame_id) and ``child_frame_id`` are copied; translation and
    rotation are the pose's position and orientation. Offsets are absolute indexes into
    the message; CDR alignment counts from just after the 4-byte encapsulation header.
    """
    if len(data) < 16 or data[:2] != _LITTLE:
        raise MalformedMessage(f"not little-endian CDR: {bytes(data[:4])!r}")
    frame_end = _string_end(data, 12, "header.frame_id")
    child = frame_end + (-(frame_end - 4) & 3)
    child_end = _string_end(data, child, "child_frame_id")
    pose = child_end + (-(child_end - 4) & 7)
    if len(data) < pose + 56:
        raise MalformedMessage(f"odometry CDR too short for its pose (length {len(data)})")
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

    The function returns None where a message carries no stamp, and raises
    :class:`MalformedMessage` where the bytes hold none (too short, not CDR). A type is stamped when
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
            return _stamp_at(data, 4)
        return read
    if name == TF_MESSAGE:
        def read_tf(data: bytes) -> int | None:
            if len(data) >= 8 and bytes(data[:2]) in (_LITTLE, _BIG) and not any(data[4:8]):
                return None                           # no transforms
            return _stamp_at(data, 8)
        return read_tf
    return None
