"""The Foxglove layout: well-formed, every message path exists in the sim's messages, every
panel is fed by the sample bag, and the 3D view is sized to the robot."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from bagcheck import read_mcap_ros2

from vibro_ros.recording.metadata import read_metadata
from vibro_ros.messages.schema import MessageDefinitions

LAYOUT = Path(__file__).resolve().parents[2] / "config" / "foxglove" / "vibro_ros.json"
# The sim's topics in the root namespace (docs/CONTRACT.md).
SIM_TOPICS = {"/odom": "nav_msgs/msg/Odometry", "/contact": "geometry_msgs/msg/WrenchStamped",
              "/friction_state": "sensor_msgs/msg/JointState", "/contact_mode": "std_msgs/msg/UInt8",
              "/robot_markers": "visualization_msgs/msg/MarkerArray",
              "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray", "/tf": "tf2_msgs/msg/TFMessage",
              "/clock": "rosgraph_msgs/msg/Clock", "/wrench": "geometry_msgs/msg/WrenchStamped",
              "/robot_description": "std_msgs/msg/String", "/joint_states": "sensor_msgs/msg/JointState",
              "/imu": "sensor_msgs/msg/Imu",
              "/tracked_pose": "geometry_msgs/msg/PoseWithCovarianceStamped"}
SAMPLE = LAYOUT.parents[2] / "bags" / "default_10s"
ROBOT_SIZE = 0.2  # [m] about the default robot's body length and height with legs (URDF)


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


def read_topics(config) -> set[str]:
    """Every topic a panel of the layout reads."""
    topics = {path.partition(".")[0] for _, path in message_paths(config)}
    for panel in config.values():
        topics |= set(panel.get("topics", {}))
        topics |= {layer["topic"] for layer in panel.get("layers", {}).values() if "topic" in layer}
        if "topicToRender" in panel:
            topics.add(panel["topicToRender"])
    return topics


def test_every_panel_is_fed_by_the_sample_bag(layout):
    recorded = {t.name for t in read_metadata(SAMPLE).topics}
    assert read_topics(layout["configById"]) <= recorded
    assert "/diagnostics" in read_topics(layout["configById"])


def test_the_3d_panel_draws_the_robot_model_at_the_robots_scale(layout):
    (panel,) = [v for k, v in layout["configById"].items() if k.startswith("3D!")]
    assert panel["followTf"] == "base_link" and panel["followMode"].startswith("follow-")
    assert panel["topics"]["/robot_description"]["visible"] is True  # the URDF: the robot model
    assert panel["topics"]["/robot_markers"]["visible"] is True  # the ground strip, the feet plate
    # camera and frame labels scaled to a robot of ROBOT_SIZE, not to a room
    assert panel["cameraState"]["distance"] <= 5 * ROBOT_SIZE
    transforms = panel["scene"]["transforms"]
    assert transforms["labelSize"] <= 0.1 * ROBOT_SIZE and transforms["axisScale"] <= 0.5
    # the odom -> base_link line is not the yellow of leg 2
    assert transforms["lineColor"].lower()[:7] not in {"#ffff00", "#e6cc1a"}


def test_lichtblick_workarounds(layout):
    """Lichtblick (the open-source fork) names panels by foxglovePanelTitle and draws nothing
    when a plot's x and y paths come from the same topic."""
    config = layout["configById"]
    for panel_id, panel in config.items():
        assert panel.get("foxglovePanelTitle"), panel_id
    path_plot = config["Plot!path"]
    assert path_plot["xAxisVal"] == "custom"
    x_topic = path_plot["xAxisPath"]["value"].partition(".")[0]
    assert all(p["value"].partition(".")[0] != x_topic for p in path_plot["paths"])
    assert path_plot["xAxisPath"]["value"] == "/tf.transforms[0].transform.translation.x"
    first_tf = next(r for r in read_mcap_ros2(SAMPLE) if r["topic"] == "/tf")["value"]
    assert first_tf["transforms"][0]["child_frame_id"] == "base_link"  # that path is the body's x
