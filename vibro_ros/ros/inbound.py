"""Bytes from outside becoming a message: the one safe decoder of every raw input.

Any participant on the ROS domain, and any Foxglove client of the live view, can send any
bytes on a topic a node subscribes to raw. ``rclpy.serialization.deserialize_message`` then
raises (``RMWError`` for truncated CDR, such as the four bytes ``00 01 00 00``), and an
exception that leaves a subscription callback ends the executor and with it the process.
:func:`decode` never raises for any input: it returns ``(message, "")`` or ``(None, reason)``,
the reason starting with its kind (:data:`MALFORMED` or :data:`OVERSIZE`) and a colon, so
that a node can refuse the input, count it by kind and log it throttled.

Every raw subscription of vibro_ros goes through here (the sim's ``wrench``, the live
view's client publishing). A new raw input (the exciter's rotor ``commands``, say) should
use :func:`decode` too, with its own ``max_bytes``, and then validate the values it takes
(finite, in range) as :func:`vibro_ros.ros.convert.wrench_to_force` does::

    msg, reason = inbound.decode(data, RotorCommand, MAX_ROTOR_COMMAND_BYTES)
    if msg is None:
        kind = reason.partition(":")[0]     # "malformed" or "oversize": count it
        ...

A message that decodes is still the sender's: :func:`canonical` gives the bytes rclpy makes
of it, which are what a node should pass on (never the bytes it was sent).
"""

from __future__ import annotations

from typing import Any

from rclpy.serialization import deserialize_message, serialize_message

MALFORMED = "malformed"      # not a CDR serialization of the type
OVERSIZE = "oversize"        # longer than the input may be
# CDR encapsulation identifiers (first two bytes): plain CDR big- and little-endian, the
# only ones rmw_fastrtps writes for ROS messages; options (bytes 2-3) are ignored.
ENCAPSULATIONS = (b"\x00\x00", b"\x00\x01")
HEADER_BYTES = 4


def decode(data: Any, msg_type: type, max_bytes: int, what: str = "") -> tuple[Any | None, str]:
    """``data`` (serialized CDR) as a ``msg_type`` message: ``(msg, "")``, or ``(None,
    reason)`` when it is longer than ``max_bytes`` (kind OVERSIZE; checked first, before
    anything is built from it) or no serialization of the type (kind MALFORMED). ``what``
    names the input in the reason (default: the type). Never raises for any ``data``."""
    what = what or type_name(msg_type)
    try:
        size = len(data)
        head = bytes(data[:2])
    except TypeError:
        return None, f"{MALFORMED}: {type(data).__name__} instead of serialized bytes"
    if size > max_bytes:
        return None, (f"{OVERSIZE}: {size} bytes serialized, more than the {max_bytes} {what} "
                      "may take")
    if size < HEADER_BYTES or head not in ENCAPSULATIONS:
        return None, (f"{MALFORMED}: {size} bytes starting {bytes(data[:4]).hex(' ') or '(none)'}"
                      f" are no CDR encapsulation ({what})")
    try:
        return deserialize_message(bytes(data), msg_type), ""
    except Exception as exc:  # noqa: BLE001 - RMWError, and whatever else a decoder raises
        text = " ".join(str(exc).split(", at ")[0].split())[:120]
        return None, f"{MALFORMED}: {size} bytes are no {type_name(msg_type)} ({what}): {text}"


def canonical(msg: Any) -> bytes:
    """The CDR bytes rclpy serializes ``msg`` to: what a node passes on after :func:`decode`."""
    return serialize_message(msg)


def type_name(msg_type: type) -> str:
    """``geometry_msgs/msg/WrenchStamped`` for the class (its module path otherwise)."""
    module = getattr(msg_type, "__module__", "").split(".")
    if len(module) >= 2 and module[1] == "msg":
        return f"{module[0]}/msg/{msg_type.__name__}"
    return getattr(msg_type, "__name__", str(msg_type))
