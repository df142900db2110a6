"""Independent readers for the recording tests: mcap + mcap-ros2-support, and rosbags.

Neither uses vibro_ros: mcap_ros2 decodes with the schema text stored in the file, rosbags
with types parsed from that same text (and its own rosbag2 reader of metadata.yaml).
``plain()`` turns messages of rclpy, rosbags or mcap_ros2 into comparable Python values.
"""

from __future__ import annotations

import array
import dataclasses
import math
import random
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def plain(value: Any) -> Any:
    """A message as nested dicts/lists of Python scalars (floats compared exactly)."""
    if hasattr(value, "get_fields_and_field_types"):  # rclpy message
        out = {}
        for name, kind in value.get_fields_and_field_types().items():
            item = getattr(value, name)
            if kind == "octet" and isinstance(item, bytes):
                item = item[0]
            elif "octet" in kind and isinstance(item, list):
                item = [b[0] if isinstance(b, bytes) else b for b in item]
            out[name] = plain(item)
        return out
    if dataclasses.is_dataclass(value) and not isinstance(value, type):  # rosbags message
        # (constants, upper case by the ROS naming rules, are fields there too)
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if f.name != "__msgtype__" and f.name != f.name.upper()}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple, numpy.ndarray, array.array)):
        return [plain(v) for v in value]
    if isinstance(value, numpy.generic):
        return value.item()
    if hasattr(type(value), "__slots__") and type(value).__module__.startswith("mcap_ros2"):
        return {name: plain(getattr(value, name)) for name in type(value).__slots__}
    return value


def mcap_files(bag: Path) -> list[Path]:
    return sorted(Path(bag).glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))


def read_mcap_ros2(bag: Path) -> list[dict[str, Any]]:
    """Every message of every file, decoded by mcap_ros2 from the stored schema text."""
    out = []
    for path in mcap_files(bag):
        with open(path, "rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()], validate_crcs=True)
            header = reader.get_header()
            assert header.profile == "ros2", header
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                assert schema is not None and schema.encoding == "ros2msg"
                assert channel.message_encoding == "cdr"
                out.append({"topic": channel.topic, "type": schema.name, "log_time": message.log_time,
                            "publish_time": message.publish_time, "data": bytes(message.data),
                            "value": plain(decoded), "channel": channel, "schema": schema})
    return out


def read_rosbags(bag: Path) -> list[dict[str, Any]]:
    """Every message through rosbags' rosbag2 reader, decoded with types parsed from the schemas."""
    out = []
    with RosbagsReader(bag) as reader:
        store = get_typestore(Stores.EMPTY)
        for connection in reader.connections:
            store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, timestamp, data in reader.messages():
            value = store.deserialize_cdr(data, connection.msgtype)
            out.append({"topic": connection.topic, "type": connection.msgtype, "log_time": timestamp,
                        "data": bytes(data), "value": plain(value)})
    return out


def f32(rng: random.Random) -> float:
    """A random float that float32 fields keep exactly."""
    return rng.randint(-4000, 4000) / 8.0


def fill(msg: Any, rng: random.Random, depth: int = 0) -> Any:
    """Give every field of an rclpy message a random value (sequences 0..3 long)."""
    import importlib
    for name, kind in msg.get_fields_and_field_types().items():
        current = getattr(msg, name)
        if kind.startswith("sequence<") or kind.endswith("]"):
            inner = kind[len("sequence<"):-1] if kind.startswith("sequence<") else kind.split("[")[0]
            inner = inner.split(",")[0]
            size = rng.choice([0, 1, 3]) if kind.startswith("sequence<") else len(current)
            if "/" in inner:
                package, type_name = inner.split("/")
                cls = getattr(importlib.import_module(f"{package}.msg"), type_name)
                values: Any = [fill(cls(), rng, depth + 1) for _ in range(size)]
            else:
                values = [scalar(inner, rng) for _ in range(size)]
            setattr(msg, name, values)
        elif hasattr(current, "get_fields_and_field_types"):
            fill(current, rng, depth + 1)
        else:
            setattr(msg, name, scalar(kind, rng))
    return msg


def scalar(kind: str, rng: random.Random) -> Any:
    if kind.startswith("string"):
        return "".join(rng.choice("abcxyz_/") for _ in range(rng.randint(0, 7)))
    if kind == "double":
        return rng.uniform(-1e3, 1e3) if rng.random() < 0.8 else math.pi
    if kind == "float":
        return f32(rng)
    if kind == "boolean":
        return rng.random() < 0.5
    if kind == "octet":
        return bytes([rng.randint(0, 255)])
    if kind in ("uint8", "char"):
        return rng.randint(0, 255)
    if kind.startswith("uint"):
        return rng.randint(0, 2 ** int(kind[4:]) - 1)
    if kind.startswith("int"):
        bits = int(kind[3:])
        return rng.randint(-2 ** (bits - 1), 2 ** (bits - 1) - 1)
    raise ValueError(f"no random value for field type {kind!r}")


def stop_process(proc: subprocess.Popen, signum: int | None, timeout: float) -> tuple[int, str, float]:
    """Send ``signum`` (None: only wait) and collect the process: (exit code, the rest of its
    output, seconds until it ended); kills it and fails if it has not ended within ``timeout``."""
    sent = time.monotonic()
    if signum is not None:
        proc.send_signal(signum)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        raise AssertionError(f"{proc.args} did not stop:\n{out}") from None
    return proc.returncode, out, time.monotonic() - sent
