"""The record node and the player over DDS: signals, record -> play -> record, bad inputs.

The record node runs as a subprocess (``python -m vibro_ros.recording.record_node``) and
the test publishes from its own isolated context, waiting for matched endpoints, never
for a fixed time.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from bagcheck import plain, read_mcap_ros2, read_rosbags, stop_process
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile
from std_msgs.msg import UInt8

from vibro_ros.exceptions import RecordingError
from vibro_ros.recording.metadata import read_metadata
from vibro_ros.recording.play import Player
from vibro_ros.recording.qos import QosProfile as QosProfile_
from vibro_ros.recording.play import main as play_main
from vibro_ros.recording.reader import BagReader
from vibro_ros.recording.scan import Salvage
from vibro_ros.recording.record_node import RecordNode, parse_args
from vibro_ros.recording.recorder import Recorder

REPO = Path(__file__).resolve().parents[2]
TIMEOUT = 20.0
# A namespace of this run's own, so that another run on the same ROS domain is not recorded.
NS = f"/rec_test_{os.getpid()}"


def odometry(i: int) -> Odometry:
    msg = Odometry()
    msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 1_000_000 + 7, 1_000_000_000)
    msg.pose.pose.position.x = i * 1e-3
    msg.pose.pose.orientation.w = 1.0
    return msg


def wrench(i: int) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i * 1_000_000 + 7, 1_000_000_000)
    msg.wrench.force.x = float(i)
    return msg


def start(module: str, ros_env, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", f"vibro_ros.recording.{module}", *args],
                            env=ros_env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)


def finish(proc: subprocess.Popen, signum: int | None = None) -> tuple[int, str]:
    code, out, _ = stop_process(proc, signum, TIMEOUT)
    return code, out


@pytest.fixture
def publisher_node(ros_context, executor):
    node = rclpy_node("recording_test_publisher", ros_context, NS)
    executor.add_node(node)
    yield node
    executor.remove_node(node)
    node.destroy_node()


def rclpy_node(name: str, context, namespace: str = "/"):
    from rclpy.node import Node
    return Node(name, context=context, namespace=namespace)


def publish_all(executor, node, wait_matched, count: int) -> None:
    """Publish ``count`` odometry, contact_mode and wrench messages once a recorder listens."""
    qos = QoSProfile(depth=1000)
    pubs = [node.create_publisher(Odometry, "odom", qos), node.create_publisher(UInt8, "contact_mode", qos),
            node.create_publisher(WrenchStamped, "wrench", qos)]
    for pub in pubs:
        assert wait_matched(executor, pub, timeout=TIMEOUT), f"no recorder on {pub.topic_name}"
    for i in range(count):
        pubs[0].publish(odometry(i))
        pubs[1].publish(UInt8(data=i % 4))
        pubs[2].publish(wrench(i))
    from rclpy.duration import Duration
    for pub in pubs:
        assert pub.wait_for_all_acked(Duration(seconds=TIMEOUT))


def check_bag(path: Path, count: int) -> None:
    info = read_metadata(path)
    counts = {t.name: t.message_count for t in info.topics}
    assert counts == {f"{NS}/odom": count, "/tf": count, f"{NS}/contact_mode": count, f"{NS}/wrench": count}
    by_mcap = read_mcap_ros2(path)
    odom = [r["value"] for r in by_mcap if r["topic"] == f"{NS}/odom"]
    assert odom == [plain(odometry(i)) for i in range(count)]
    assert [r["value"] for r in by_mcap if r["topic"] == f"{NS}/wrench"] == \
        [plain(wrench(i)) for i in range(count)]
    assert [r["publish_time"] for r in by_mcap if r["topic"] == f"{NS}/odom"] == \
        [i * 1_000_000 + 7 for i in range(count)]
    assert len(read_rosbags(path)) == 4 * count
    times = [r["log_time"] for r in by_mcap]
    assert times == sorted(times)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_record_node_finalizes_on_sigint_and_sigterm(tmp_path, ros_env, executor, publisher_node,
                                                     wait_matched, signum):
    proc = start("record_node", ros_env, "-o", str(tmp_path / "bag"), "--namespace", NS)
    try:
        publish_all(executor, publisher_node, wait_matched, 150)
    finally:
        code, out = finish(proc, signum)
    assert code == 0, out
    assert "600 messages" in out
    check_bag(tmp_path / "bag", 150)


def test_record_node_after_sigkill_recovers_to_the_last_chunk(tmp_path, ros_env, executor,
                                                             publisher_node, wait_matched):
    proc = start("record_node", ros_env, "-o", str(tmp_path / "bag"), "--flush-interval", "0.1", "--namespace", NS,
                 "odom", "contact_mode", "wrench")
    try:
        publish_all(executor, publisher_node, wait_matched, 100)
        deadline = time.monotonic() + TIMEOUT
        while sum(1 for _ in Salvage(tmp_path / "bag" / "bag_0.mcap").messages()) < 400:
            assert time.monotonic() < deadline, "recorder never flushed"
            time.sleep(0.05)
    finally:
        code, _ = finish(proc, signal.SIGKILL)
    assert code == -signal.SIGKILL
    assert not (tmp_path / "bag" / "metadata.yaml").exists()
    with pytest.raises(RecordingError, match="recover"):
        BagReader(tmp_path / "bag")
    result = subprocess.run([sys.executable, "-m", "vibro_ros.recording.recover", str(tmp_path / "bag")],
                            env=ros_env, cwd=REPO, capture_output=True, text=True, timeout=TIMEOUT)
    assert result.returncode == 0, result.stderr
    check_bag(tmp_path / "bag", 100)


def test_record_play_record_gives_identical_messages(tmp_path, ros_env):
    with Recorder(tmp_path / "first", background=False, namespace=NS) as recorder:
        for i in range(200):
            stamp = i * 1_000_000 + 7
            recorder.record("odom", odometry(i), stamp)
            recorder.record("contact_mode", UInt8(data=i % 4), stamp)
            recorder.record("wrench", wrench(i), stamp)
    rec = start("record_node", ros_env, "-o", str(tmp_path / "second"), "--namespace", NS,
                "odom", "contact_mode", "wrench", "/tf")
    play = start("play", ros_env, str(tmp_path / "first"), "--wait-for-subscribers", str(TIMEOUT))
    code, out = finish(play)
    assert code == 0, out
    assert "published 800 messages" in out  # 200 each of odom, contact_mode, wrench and /tf
    code, out = finish(rec, signal.SIGINT)
    assert code == 0, out
    first, second = read_mcap_ros2(tmp_path / "first"), read_mcap_ros2(tmp_path / "second")
    for topic in (f"{NS}/odom", f"{NS}/contact_mode", f"{NS}/wrench", "/tf"):
        a = [r for r in first if r["topic"] == topic]
        b = [r for r in second if r["topic"] == topic]
        assert [r["value"] for r in a] == [r["value"] for r in b], topic
        # the same CDR bytes; DDS pads payloads to a multiple of 4 with zeros (readers allow that)
        for x, y in zip(a, b):
            exact, sent = x["data"], y["data"]
            assert sent[:len(exact)] == exact and sent[len(exact):] == bytes(-len(exact) % 4), topic
        if topic != f"{NS}/contact_mode":  # stamped: publish_time is the header stamp
            assert [r["publish_time"] for r in a] == [r["publish_time"] for r in b], topic
    # replayed with the recorded timing: 0.2 s of log time spans about 0.2 s of receive time
    received = [r["log_time"] for r in second if r["topic"] == f"{NS}/odom"]
    assert 0.1e9 < received[-1] - received[0] < 2.0e9


def test_record_node_refuses_bad_inputs(tmp_path, ros_context, ros_env):
    def node(*argv):
        return RecordNode(parse_args(list(argv)), context=ros_context)
    with pytest.raises(RecordingError, match="nosuch_msgs/msg/Thing is not importable"):
        node("-o", str(tmp_path / "a"), "--type", "x=nosuch_msgs/msg/Thing")
    assert not (tmp_path / "a").exists()
    with pytest.raises(RecordingError, match="output folder does not exist"):
        node("-o", str(tmp_path / "missing" / "bag"))
    (tmp_path / "exists").mkdir()
    with pytest.raises(RecordingError, match="bag already exists"):
        node("-o", str(tmp_path / "exists"))
    with pytest.raises(SystemExit):
        parse_args(["--type", "no_equals_sign"])
    result = subprocess.run([sys.executable, "-m", "vibro_ros.recording.record_node", "-o",
                             str(tmp_path / "exists")], env=ros_env, cwd=REPO, capture_output=True,
                            text=True, timeout=TIMEOUT)
    assert result.returncode == 2 and "bag already exists" in result.stderr


def test_record_node_skips_types_that_are_not_importable(tmp_path, ros_context):
    recorder = RecordNode(parse_args(["-o", str(tmp_path / "bag"), "/thing"]), context=ros_context)
    try:
        with pytest.raises(RecordingError, match="nosuch_msgs/msg/Thing is not importable"):
            recorder.subscribe("/thing", "nosuch_msgs/msg/Thing", [QosProfile_()])
    finally:
        recorder.close()
        recorder.destroy_node()
    assert read_metadata(tmp_path / "bag").message_count == 0


def play_options(**values) -> argparse.Namespace:
    defaults = dict(rate=1.0, loop=False, start_offset=0.0, clock=0.0, topics=None, wait_for_subscribers=0.0)
    return argparse.Namespace(**{**defaults, **values})


def test_player_rate_offset_loop_and_clock(tmp_path, ros_context, executor, wait_matched, spin_until):
    with Recorder(tmp_path / "bag", background=False, derive_tf=False, namespace=NS) as recorder:
        for i in range(50):  # 0.49 s of log time
            recorder.record("contact_mode", UInt8(data=i), i * 10_000_000)
    listener = rclpy_node("recording_test_listener", ros_context)
    executor.add_node(listener)
    got, clocks = [], []
    from rosgraph_msgs.msg import Clock
    listener.create_subscription(UInt8, f"{NS}/contact_mode", lambda m: got.append(m.data), 1000)
    listener.create_subscription(Clock, "/clock", lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec), 1000)
    spinning = threading.Event()

    def spin():
        while not spinning.is_set():
            executor.spin_once(timeout_sec=0.01)

    with BagReader(tmp_path / "bag") as bag:
        player = Player(bag, play_options(rate=4.0, start_offset=0.25, clock=100.0), context=ros_context)
        executor.add_node(player)
        assert wait_matched(executor, player.publishers_by_topic[f"{NS}/contact_mode"], timeout=TIMEOUT)
        thread = threading.Thread(target=spin)
        thread.start()
        try:
            began = time.monotonic()
            assert player.play(lambda: True) == 25
            took = time.monotonic() - began
            assert spin_until_quiet(lambda: len(got) >= 25)
            assert got == list(range(25, 50))
            assert 0.03 < took < 3.0  # 0.24 s of log time at 4x: 0.06 s, a loaded machine more
            ours = [c for c in clocks if 250_000_000 <= c <= 490_000_000]  # (/clock is global)
            assert len(ours) >= 3 and ours == sorted(ours)
            player.options.loop = True
            player.play(lambda: len(got) < 75)  # loops until two more passes have arrived
            assert got[25:75] == list(range(25, 50)) * 2
        finally:
            spinning.set()
            thread.join()
            executor.remove_node(player)
            player.destroy_node()
    executor.remove_node(listener)
    listener.destroy_node()


def spin_until_quiet(predicate, timeout: float = TIMEOUT) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_play_refuses_what_is_not_a_whole_bag(tmp_path, capsys):
    assert play_main(["play", str(tmp_path / "nowhere")]) == 2
    assert "not a bag" in capsys.readouterr().err
    with Recorder(tmp_path / "bag", background=False) as recorder:
        for i in range(50):
            recorder.record("odom", odometry(i), i)
    path = tmp_path / "bag" / "bag_0.mcap"
    path.write_bytes(path.read_bytes()[:-100])
    assert play_main(["play", str(tmp_path / "bag")]) == 2
    err = capsys.readouterr().err
    assert "truncated MCAP file" in err and "recover" in err
    path.write_bytes(b"\x00" * 400)
    assert play_main(["play", str(tmp_path / "bag")]) == 2
    assert "not an MCAP file" in capsys.readouterr().err
