"""Schema texts (ros2msg) built from the installed .msg files, the embedded TFMessage, type hashes."""

from __future__ import annotations

import importlib
import json
import re
import sys
from pathlib import Path

import pytest
from rosbags.typesys import get_types_from_msg

from vibro_ros.exceptions import RecordingError
from vibro_ros.messages.schema import (SEPARATOR, Field, MessageDefinitions, UnknownTypeError,
                                        normalize_type_name, parse_fields)

SIM_TYPES = ["geometry_msgs/msg/WrenchStamped", "nav_msgs/msg/Odometry", "sensor_msgs/msg/JointState",
             "std_msgs/msg/UInt8", "visualization_msgs/msg/MarkerArray",
             "diagnostic_msgs/msg/DiagnosticArray", "rosgraph_msgs/msg/Clock"]
OTHER_TYPES = ["std_msgs/msg/Empty", "sensor_msgs/msg/PointCloud2", "sensor_msgs/msg/CameraInfo",
               "trajectory_msgs/msg/JointTrajectory", "visualization_msgs/msg/InteractiveMarkerUpdate"]


def share_text(type_name: str) -> str:
    package, _, name = type_name.split("/")
    return (Path(sys.prefix) / "share" / package / "msg" / f"{name}.msg").read_text()


def nested_types(type_name: str) -> list[str]:
    """Nested types from the rclpy class (not from the text), as 'pkg/Type', sorted."""
    package, _, name = type_name.split("/")
    cls = getattr(importlib.import_module(f"{package}.msg"), name)
    found = set()
    for kind in cls.get_fields_and_field_types().values():
        match = re.search(r"([a-z_0-9]+/[A-Za-z0-9_]+)", kind)
        if match:
            found.add(match.group(1))
    return sorted(found)


def reference_schema(type_name: str) -> str:
    """rosbag2's full text, with dependencies taken from rclpy introspection."""
    seen: set[str] = set()

    def text(name: str) -> str:
        parts = [share_text(name)]
        for dep in nested_types(name):
            if dep not in seen:
                seen.add(dep)
                parts.append(f"\n{'=' * 80}\nMSG: {dep}\n")
                parts.append(text(normalize_type_name(dep)))
        return "".join(parts)

    return text(type_name)


@pytest.mark.parametrize("type_name", SIM_TYPES + OTHER_TYPES)
def test_schema_text_is_built_from_the_installed_msg_files(type_name):
    defs = MessageDefinitions()
    text = defs.schema_text(type_name)
    assert text == reference_schema(type_name)
    assert text.startswith(share_text(type_name))
    sections = text.split(f"\n{SEPARATOR}\n")
    names = [s.split("\n", 1)[0] for s in sections[1:]]
    assert all(re.fullmatch(r"MSG: [a-z_0-9]+/[A-Za-z0-9_]+", n) for n in names), names
    assert len(names) == len(set(names)), "each nested type appears once"
    # rosbags parses the whole text into every type the message needs
    types = get_types_from_msg(text, type_name)
    assert {normalize_type_name(n[5:]) for n in names} | {type_name} == set(types)


def test_schema_is_cached_and_matches_rosbag2_example_layout():
    defs = MessageDefinitions()
    first = defs.schema_text("std_msgs/Header")
    assert defs.schema_text("std_msgs/msg/Header") is first
    assert first == (share_text("std_msgs/msg/Header") + f"\n{SEPARATOR}\nMSG: builtin_interfaces/Time\n"
                     + share_text("builtin_interfaces/msg/Time"))


def test_tf_message_is_embedded_with_its_jazzy_hash():
    defs = MessageDefinitions(prefixes=[Path(sys.prefix)])
    assert defs.msg_text("tf2_msgs/msg/TFMessage") == "geometry_msgs/TransformStamped[] transforms\n"
    text = defs.schema_text("tf2_msgs/msg/TFMessage")
    assert f"{SEPARATOR}\nMSG: geometry_msgs/TransformStamped\n" in text
    assert "MSG: std_msgs/Header" in text and "MSG: geometry_msgs/Quaternion" in text
    assert set(get_types_from_msg(text, "tf2_msgs/msg/TFMessage")) >= {
        "tf2_msgs/msg/TFMessage", "geometry_msgs/msg/TransformStamped", "geometry_msgs/msg/Transform"}
    calculate = pytest.importorskip("rosidl_generator_type_description").calculate_type_hash
    stamped = json.loads((Path(sys.prefix) / "share/geometry_msgs/msg/TransformStamped.json").read_text())
    described = stamped["type_description_msg"]
    refs = {r["type_name"]: r for r in described["referenced_type_descriptions"]}
    refs[described["type_description"]["type_name"]] = described["type_description"]
    tf = {"type_description": {"type_name": "tf2_msgs/msg/TFMessage", "fields": [{
        "name": "transforms", "default_value": "",
        "type": {"type_id": 145, "capacity": 0, "string_capacity": 0,
                 "nested_type_name": "geometry_msgs/msg/TransformStamped"}}]},
        "referenced_type_descriptions": [refs[k] for k in sorted(refs)]}
    assert defs.type_hash("tf2_msgs/msg/TFMessage") == calculate(tf)


@pytest.mark.parametrize("type_name", SIM_TYPES)
def test_type_hash_comes_from_the_type_description_file(type_name):
    package, _, name = type_name.split("/")
    data = json.loads((Path(sys.prefix) / "share" / package / "msg" / f"{name}.json").read_text())
    expected = next(h["hash_string"] for h in data["type_hashes"] if h["type_name"] == type_name)
    assert MessageDefinitions().type_hash(type_name) == expected
    assert expected.startswith("RIHS01_")


@pytest.mark.parametrize("bad", ["nav_msgs/srv/Odometry", "Odometry", "nav_msgs//Odometry", "1pkg/Type", ""])
def test_bad_type_names_are_refused_with_the_name(bad):
    with pytest.raises(UnknownTypeError, match=re.escape(repr(bad))):
        normalize_type_name(bad)


def test_unknown_type_names_the_type_and_the_search_path():
    with pytest.raises(UnknownTypeError, match=r"'nosuch_msgs/msg/Thing'.*nosuch_msgs/msg/Thing\.msg"):
        MessageDefinitions().schema_text("nosuch_msgs/Thing")
    assert isinstance(UnknownTypeError("x"), RecordingError)
    assert not MessageDefinitions().has("nosuch_msgs/msg/Thing")
    assert MessageDefinitions().type_hash("nosuch_msgs/msg/Thing") == ""


def test_message_classes_name_their_type():
    from nav_msgs.msg import Odometry
    assert normalize_type_name(Odometry) == normalize_type_name(Odometry()) == "nav_msgs/msg/Odometry"
    with pytest.raises(UnknownTypeError):
        normalize_type_name(3.0)


def test_parse_fields_skips_constants_and_comments_and_reads_arrays():
    text = ("# comment\nint32 FOO=1  # constant\nstring BAR = \"x#y\"\n"
            "float64[36] covariance # six by six\nPoint[] points\nstring<=8 name \"dflt\"\n"
            "uint8[<=4] small\nstd_msgs/Header header\n\n")
    assert parse_fields(text, "geometry_msgs") == (
        Field("covariance", "float64", "fixed", 36),
        Field("points", "geometry_msgs/msg/Point", "sequence", None),
        Field("name", "string"),
        Field("small", "uint8", "sequence", 4),
        Field("header", "std_msgs/msg/Header"))
    with pytest.raises(UnknownTypeError, match="line 1"):
        parse_fields("float64\n", "x")
