"""Seeded hostile bytes for a node's message inputs: random bytes, mutations of real
serializations, and real serializations with extreme values.

Any participant on a ROS domain (and any Foxglove client of the live view) can send any
bytes on a topic. :func:`cases` yields a reproducible stream of payloads for one message type,
for feeding a node's callbacks in-process (thousands a second) or publishing raw over DDS
(``publisher.publish(data)`` sends bytes as they are)::

    for data in fuzz.cases(WrenchStamped, seed=22, count=2000):
        node.wrench_callback(data)          # must never raise

Kinds, in turn: ``random`` (random bytes, 0..MAX_RANDOM long, half of them behind a valid CDR
header), ``mutated`` (a serialization of the type with random values, then bytes flipped,
inserted, deleted, truncated or a 32-bit field overwritten with a huge count) and
``extreme`` (a valid serialization whose float fields are NaN, inf, 1e308, -0.0, subnormal or
huge, whose strings are long or not UTF-8 and whose integers are at their limits).
"""

from __future__ import annotations

import math
import random
import struct
from typing import Any, Iterator

from vibro_ros.messages.cdr import CdrEncoders

MAX_RANDOM = 300           # [bytes] longest random payload
MAX_STRING = 2000          # [characters] longest string in an extreme message
CDR_HEADERS = (b"\x00\x01\x00\x00", b"\x00\x00\x00\x00")
EXTREME_FLOATS = (math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0, 5e-324, 1e-300,
                  1e30, -1e30, 1.0000000001e3, 1e6)
INT_LIMITS = {"int8": (-2**7, 2**7 - 1), "uint8": (0, 2**8 - 1), "octet": (0, 2**8 - 1),
              "byte": (0, 2**8 - 1), "char": (0, 2**8 - 1),
              "int16": (-2**15, 2**15 - 1), "uint16": (0, 2**16 - 1),
              "int32": (-2**31, 2**31 - 1), "uint32": (0, 2**32 - 1),
              "int64": (-2**63, 2**63 - 1), "uint64": (0, 2**64 - 1)}
KINDS = ("random", "mutated", "extreme")


def cases(msg_type: type, seed: int, count: int) -> Iterator[bytes]:
    """``count`` payloads for ``msg_type`` from ``seed`` (the same every run)."""
    rng = random.Random(f"{seed}:{msg_type.__module__}.{msg_type.__name__}")
    # exact CDR with zero padding (rclpy's serialize_message leaves its padding as it finds
    # it, so its bytes differ from run to run)
    serialize = CdrEncoders().encoder(msg_type, rclpy=True)
    for i in range(count):
        kind = KINDS[i % len(KINDS)]
        if kind == "random":
            yield random_bytes(rng)
        elif kind == "mutated":
            yield mutate(rng, serialize(filled(msg_type, rng, extreme=False)))
        else:
            yield serialize(filled(msg_type, rng, extreme=True))


def random_bytes(rng: random.Random) -> bytes:
    """0..MAX_RANDOM random bytes, half of them behind a valid CDR header."""
    body = rng.randbytes(rng.randrange(MAX_RANDOM + 1))
    return rng.choice(CDR_HEADERS) + body if rng.random() < 0.5 else body


def mutate(rng: random.Random, data: bytes) -> bytes:
    """``data`` with one to four random mutations."""
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        how = rng.randrange(6)
        at = rng.randrange(len(out) + 1)
        if how == 0 and out:                        # flip bits of a byte
            out[min(at, len(out) - 1)] ^= 1 << rng.randrange(8)
        elif how == 1:                              # insert bytes
            out[at:at] = rng.randbytes(rng.randint(1, 16))
        elif how == 2 and out:                      # delete bytes
            del out[at:at + rng.randint(1, 16)]
        elif how == 3:                              # truncate
            del out[at:]
        elif how == 4 and len(out) >= 8:            # a length or count field made huge
            at = 4 + 4 * rng.randrange(max(1, (len(out) - 8) // 4))
            out[at:at + 4] = struct.pack("<I", rng.choice((0, 2**31 - 1, 2**32 - 1, 65536)))
        else:                                       # a double field made non-finite
            if len(out) >= 12:
                at = 4 + 8 * rng.randrange(max(1, (len(out) - 12) // 8))
                out[at:at + 8] = struct.pack("<d", rng.choice((math.nan, math.inf, -1e308)))
    return bytes(out)


def filled(msg_type: type, rng: random.Random, *, extreme: bool) -> Any:
    """A ``msg_type`` with every field set at random (``extreme``: from the extreme values)."""
    msg = msg_type()
    for name, kind in msg_type.get_fields_and_field_types().items():
        setattr(msg, name, _value(getattr(msg, name), kind, rng, extreme))
    return msg


def _value(current: Any, kind: str, rng: random.Random, extreme: bool) -> Any:
    if hasattr(current, "get_fields_and_field_types"):          # a nested message
        return filled(type(current), rng, extreme=extreme)
    if kind in ("double", "float"):
        if extreme:
            value = rng.choice(EXTREME_FLOATS)
            return value if kind == "double" or not math.isfinite(value) or abs(value) < 3e38 \
                else math.copysign(math.inf, value)
        return rng.uniform(-1e3, 1e3)
    if kind in INT_LIMITS:
        lo, hi = INT_LIMITS[kind]
        value = rng.choice((lo, hi, 0)) if extreme else rng.randint(max(lo, -1000), min(hi, 1000))
        return bytes([value]) if kind in ("octet", "byte") else value
    if kind == "boolean":
        return rng.random() < 0.5
    if kind == "string":
        if not extreme:
            return "".join(rng.choices("abcdefgh_/", k=rng.randrange(12)))
        return rng.choice(("", "\u00e9\u2603" * rng.randrange(MAX_STRING // 2),
                           "x" * rng.randrange(MAX_STRING), "\x01\x7f" * 8))
    if isinstance(current, list) or kind.startswith("sequence<") or "[" in kind:
        return current           # arrays keep their (valid) contents
    return current
