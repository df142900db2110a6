"""The record node asks for what the publishers offer, decided when a publisher appears (as
rosbag2's recorder does): a latched (transient-local) topic is recorded even when a
transient-local listener was on the topic first, by every one of several recorders started
together; a publisher that offers less later gets a weaker subscription."""

from __future__ import annotations

import os

import pytest
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.reader import BagReader
from vibro_ros.recording.record_node import RecordNode, parse_args

TIMEOUT = 20.0   # [s] wall for DDS on a busy box
NS = f"/rec_qos_{os.getpid()}"
TOPIC = f"{NS}/robot_description"
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
RECORDERS = 3


@pytest.fixture
def nodes(ros_context, executor):
    made = []

    def make(node):
        executor.add_node(node)
        made.append(node)
        return node
    yield make
    for node in reversed(made):
        executor.remove_node(node)
        if isinstance(node, RecordNode):
            node.close()
        node.destroy_node()


def recorder(tmp_path, context, name: str) -> RecordNode:
    return RecordNode(parse_args(["-o", str(tmp_path / name), TOPIC]), context=context)


def test_a_latched_topic_is_recorded_when_a_listener_was_there_first(tmp_path, ros_context,
                                                                     executor, nodes,
                                                                     spin_until):
    listener = nodes(Node("robot_viewer", context=ros_context))
    listener.create_subscription(String, TOPIC, lambda msg: None, LATCHED)
    recorders = [nodes(recorder(tmp_path, ros_context, f"bag{i}")) for i in range(RECORDERS)]
    # every recorder knows the topic's type from the listener alone, and looks at the graph
    for rec in recorders:
        assert spin_until(executor, lambda rec=rec: TOPIC in dict(rec.get_topic_names_and_types()),
                          TIMEOUT)
        rec.discover_callback()
    sim = nodes(Node("vibro_sim", context=ros_context))
    sim.create_publisher(String, TOPIC, LATCHED).publish(String(data="<robot/>"))
    assert spin_until(executor, lambda: all(r.recorder.received().get(TOPIC) == 1
                                            for r in recorders), TIMEOUT), \
        [r.recorder.received() for r in recorders]
    for i, rec in enumerate(recorders):
        rec.close()
        (topic,) = [t for t in read_metadata(tmp_path / f"bag{i}").topics if t.name == TOPIC]
        assert topic.message_count == 1
        assert [q.durability for q in topic.offered_qos_profiles] == ["transient_local"]
        with BagReader(tmp_path / f"bag{i}") as bag:
            assert [m.topic for m in bag.messages()] == [TOPIC]


def test_a_publisher_that_offers_less_gets_a_weaker_subscription(tmp_path, ros_context,
                                                                 executor, nodes, spin_until,
                                                                 wait_matched):
    rec = nodes(recorder(tmp_path, ros_context, "bag"))
    first = nodes(Node("latched_talker", context=ros_context))
    first.create_publisher(String, TOPIC, LATCHED).publish(String(data="latched"))
    assert spin_until(executor, lambda: rec.recorder.received().get(TOPIC) == 1, TIMEOUT)
    other = nodes(Node("plain_talker", context=ros_context))
    plain = other.create_publisher(String, TOPIC, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    assert wait_matched(executor, plain, timeout=TIMEOUT), "the recorder never took it on"
    plain.publish(String(data="plain"))
    assert spin_until(executor, lambda: rec.recorder.received().get(TOPIC) == 2, TIMEOUT)
    rec.close()
    with BagReader(tmp_path / "bag") as bag:   # the latched message once, not again
        assert len([m for m in bag.messages() if m.topic == TOPIC]) == 2
