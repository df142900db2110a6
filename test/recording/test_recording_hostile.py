"""Hostile input and bounds of the recording tools (issue 22): a malformed message does not end
``record`` (item 2), split sizes and durations have minimums (item 9), a loop of ``play``
takes a minimum period (item 10)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from bagcheck import stop_process
from geometry_msgs.msg import WrenchStamped
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile

from vibro_ros.recording.metadata import read_metadata

REPO = Path(__file__).resolve().parents[2]
TIMEOUT = 20.0
NS = f"/rec_hostile_{os.getpid()}"
FOUR_BYTES = b"\x00\x01\x00\x00"


def raw_messages(bag: Path) -> list[tuple[str, bytes]]:
    """(topic, payload) of every message in the bag, not decoded (mcap's own reader)."""
    out = []
    for path in sorted(bag.glob("*.mcap")):
        with path.open("rb") as f:
            out += [(c.topic, bytes(m.data)) for _, c, m in make_reader(f).iter_messages()]
    return out


def test_record_keeps_malformed_messages_as_they_came_and_runs_on(tmp_path, ros_context,
                                                                  executor, wait_matched, ros_env):
    """The four bytes on wrench and on odom used to end record with a struct.error."""
    bag = tmp_path / "bag"
    proc = subprocess.Popen([sys.executable, "-m", "vibro_ros.recording.record_node", "-o",
                             str(bag), "--namespace", NS, "odom", "wrench"], env=ros_env,
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    node = Node("hostile_publisher", context=ros_context, namespace=NS)
    executor.add_node(node)
    try:
        pubs = [node.create_publisher(cls, topic, QoSProfile(depth=100))
                for cls, topic in ((WrenchStamped, "wrench"), (Odometry, "odom"))]
        for pub in pubs:
            assert wait_matched(executor, pub, timeout=TIMEOUT)
        good = [WrenchStamped(), Odometry()]
        good[1].header.frame_id, good[1].child_frame_id = "odom", "base_link"
        for _ in range(3):
            for pub, msg in zip(pubs, good):
                pub.publish(FOUR_BYTES)
                pub.publish(msg)
        for pub in pubs:
            assert pub.wait_for_all_acked(Duration(seconds=TIMEOUT))
    finally:
        executor.remove_node(node)
        node.destroy_node()
        code, out, _ = stop_process(proc, signal.SIGINT, TIMEOUT)
    assert code == 0 and "Traceback" not in out, out
    assert "6 malformed, recorded as they came" in out
    messages = raw_messages(bag)
    for topic in (f"{NS}/wrench", f"{NS}/odom"):
        payloads = [data for t, data in messages if t == topic]
        assert len(payloads) == 6 and payloads.count(FOUR_BYTES) == 3
    # /tf only from the odometry that is one
    assert sum(t == "/tf" for t, _ in messages) == 3
    assert read_metadata(bag).message_count == 15
