"""The Foxglove layout: well-formed, and every message path exists in the sim's messages."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from vibro_ros.recording.schema import MessageDefinitions

LAYOUT = Path(__file__).resolve().parents[2] / "config" / "foxglove" / "vibro_ros.json"
# The sim's topics in the root namespace (docs/CONTRACT.md).
SIM_TOPICS = {"/odom": "nav_msgs/msg/Odometry", "/contact": "geometry_msgs/msg/WrenchStamped",
              "/friction_state": "sensor_msgs/msg/JointState", "/contact_mode": "std_msgs/msg/UInt8",
              "/robot_markers": "visualization_msgs/msg/MarkerArray",
              "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray", "/tf": "tf2_msgs/msg/TFMessage",
              "/clock": "rosgraph_msgs/msg/Clock", "/wrench": "geometry_msgs/msg/WrenchStamped"}


def panels(node):
    if isinstance(node, str):
        return [node]
    return panels(node["first"]) + panels(node["second"])


def message_paths(config):
    for panel_id, panel in config.items():
        for item in panel.get("paths", []):
            yield panel_id, item["value"]
        if "xAxisPath" in panel:
            yield panel_id, panel["xAxisPath"]["value"]


def resolve(path: str, defs: MessageDefinitions) -> str:
    """The primitive type at the end of a Foxglove message path like /odom.pose.pose.position.x."""
    topic, _, rest = path.partition(".")
    assert topic in SIM_TOPICS, f"{path}: {topic} is not a sim topic"
    kind = SIM_TOPICS[topic]
    for part in rest.split("."):
        name, index = re.fullmatch(r"([a-z_0-9]+)(\[\d+\])?", part).groups()
        field = {f.name: f for f in defs.fields(kind)}.get(name)
        assert field is not None, f"{path}: {kind} has no field {name!r}"
        assert bool(index) == bool(field.array), f"{path}: index use does not match {field}"
        kind = field.type
    return kind


@pytest.fixture(scope="module")
def layout():
    return json.loads(LAYOUT.read_text())


def test_layout_is_well_formed(layout):
    assert set(layout) >= {"configById", "layout", "globalVariables", "userNodes", "playbackConfig"}
    ids = panels(layout["layout"])
    assert sorted(ids) == sorted(layout["configById"])
    kinds = {i.split("!")[0] for i in ids}
    assert kinds >= {"3D", "Plot", "StateTransitions"}


def test_every_message_path_exists(layout):
    defs = MessageDefinitions()
    found = {}
    for panel_id, path in message_paths(layout["configById"]):
        found[path] = resolve(path, defs)
        assert found[path] in ("float64", "uint8"), (panel_id, path, found[path])
    assert {"/odom.pose.pose.position.x", "/odom.pose.pose.position.z", "/odom.twist.twist.linear.x",
            "/odom.twist.twist.linear.z", "/contact.wrench.force.z", "/contact.wrench.force.x",
            "/contact_mode.data"} <= set(found)


def test_the_3d_panel_follows_base_link_and_shows_the_markers(layout):
    (panel,) = [v for k, v in layout["configById"].items() if k.startswith("3D!")]
    assert panel["followTf"] == "base_link" and panel["followMode"].startswith("follow-")
    assert panel["topics"]["/robot_markers"]["visible"] is True
    path_plot = layout["configById"]["Plot!path"]
    assert path_plot["xAxisVal"] == "custom"
    assert path_plot["xAxisPath"]["value"] == "/odom.pose.pose.position.x"
