"""The sim node's in-process recording (its ``record`` setting) gives a whole bag."""

from __future__ import annotations

import pytest
from bagcheck import read_mcap_ros2, read_rosbags

from vibro_ros.recording.metadata import read_metadata

sim_node = pytest.importorskip("vibro_ros.ros.sim_node")


def test_sim_records_every_published_message(tmp_path, ros_context):
    from rclpy.parameter import Parameter
    bag = tmp_path / "sim"
    node = sim_node.VibroSim(run_timer=False, context=ros_context, parameter_overrides=[
        Parameter("record", value=str(bag)), Parameter("publish_rate", value=200.0)])
    try:
        node.advance(0.5)
    finally:
        node.close()
        node.destroy_node()
    info = read_metadata(bag)
    counts = {t.name: t.message_count for t in info.topics}
    expected = {"/odom", "/contact", "/friction_state", "/contact_mode", "/robot_markers", "/clock", "/tf"}
    assert expected <= set(counts)
    assert {counts[t] for t in expected} == {100}  # 0.5 s at 200 Hz
    records = read_mcap_ros2(bag)
    odom = [r for r in records if r["topic"] == "/odom"]
    assert [r["log_time"] for r in odom] == [5_000_000 * (i + 1) for i in range(100)]
    tf = [r["value"]["transforms"][0] for r in records if r["topic"] == "/tf"]
    assert tf[-1]["transform"]["translation"]["x"] == odom[-1]["value"]["pose"]["pose"]["position"]["x"]
    assert tf[-1]["header"]["frame_id"] == "odom" and tf[-1]["child_frame_id"] == "base_link"
    assert len(read_rosbags(bag)) == len(records) == info.message_count
