"""Malformed bytes from outside: the four raw CDR bytes ``00 01 00 00`` as a
WrenchStamped on ``wrench`` used to end the sim (exit 1), error the pytest harness, and pass
through the live view unchecked. Now they are refused, counted (``rejected_malformed``) and
logged throttled, over DDS from another process, in the harness and from a Foxglove client."""

from __future__ import annotations

import signal
import socket
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile
import pytest
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from simcheck import REPO_ROOT, diagnostics_values, finish

FOUR_BYTES = b"\x00\x01\x00\x00"
START_TIMEOUT = 30.0   # [s] wall: interpreter start, imports and DDS discovery on a busy box
FOXGLOVE_CLIENT = REPO_ROOT / "scripts" / "campaign_foxglove.py"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_four_raw_bytes_on_wrench_are_refused_and_the_sim_runs_on(
        executor, probe, spin_until, wait_matched, sim_process):
    proc = sim_process("--ros-args", "-p", "status_period:=0.0")
    probe.listen("/clock", Clock)
    diagnostics = probe.listen("/diagnostics", DiagnosticArray)
    pub = probe.create_publisher(WrenchStamped, "wrench", QoSProfile(depth=10))
    assert wait_matched(executor, pub, timeout=START_TIMEOUT)
    assert wait_matched(executor, diagnostics, timeout=START_TIMEOUT)
    command = WrenchStamped()
    command.wrench.force.x = 5.0

    def report() -> dict[str, str]:
        got = probe.received["/diagnostics"]
        return diagnostics_values(got[-1]) if got else {}

    def held() -> bool:
        # (again and again: a reliable writer may see the match before the reader does and
        # the first samples then miss it)
        pub.publish(FOUR_BYTES)             # raw: rclpy sends the bytes as they are
        pub.publish(command)
        return (report().get("command_active") == "True"
                and int(report().get("rejected_malformed", 0)) >= 1)

    assert spin_until(executor, held, timeout=START_TIMEOUT), report()
    assert proc.poll() is None
    clock = probe.received["/clock"][-1].clock.sec
    assert spin_until(executor, lambda: probe.received["/clock"][-1].clock.sec > clock)
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0 and "Traceback" not in out, out
    refusals = [line for line in out.splitlines() if "rejected wrench command" in line]
    assert refusals and "malformed: 4 bytes" in refusals[0]
    rejected = int(report()["rejected_malformed"])
    assert len(refusals) < rejected or rejected == 1   # throttled


def test_four_raw_bytes_in_the_harness_are_counted_not_raised(vibro_sim):
    sender = vibro_sim.add_node(Node("sender", context=vibro_sim.context))
    pub = sender.create_publisher(WrenchStamped, "wrench", QoSProfile(depth=10))
    assert vibro_sim.wait_matched(pub)
    pub.publish(FOUR_BYTES)
    vibro_sim.advance(0.1)                  # raised RMWError out of advance before
    assert vibro_sim.node.stats.rejected == {"malformed": 1}
    command = WrenchStamped()
    command.wrench.force.x = 5.0
    pub.publish(command)
    vibro_sim.advance(0.1)
    assert vibro_sim.node.loop.command == (5.0, 0.0) and vibro_sim.never_failed


def foxglove_client(ros_env, port: int, topic: str, *args: str) -> subprocess.CompletedProcess:
    """The campaign's hostile Foxglove client, a process of its own (scripts/)."""
    return subprocess.run([sys.executable, str(FOXGLOVE_CLIENT), "--url",
                           f"ws://127.0.0.1:{port}", "--topic", topic, *args], env=ros_env,
                          capture_output=True, text=True, timeout=120)


def test_a_foxglove_client_cannot_pass_malformed_bytes_on(make_sim, executor, spin_until, probe,
                                                          ros_env, wait_matched):
    """The live view decodes a client's message before it republishes it: the four bytes are
    refused (counted with the DDS refusals), a good wrench is republished as rclpy's bytes."""
    pytest.importorskip("foxglove")
    pytest.importorskip("websockets")      # (the client's)
    port = free_port()
    sim = make_sim(foxglove_port=port)
    seen = []
    sub = probe.create_subscription(WrenchStamped, "wrench", seen.append,
                                    QoSProfile(depth=100), raw=True)
    assert wait_matched(executor, sub)   # the live view's publisher
    good = WrenchStamped()
    good.wrench.force.x = 7.0
    done = foxglove_client(ros_env, port, "/wrench", "--send", FOUR_BYTES.hex(),
                           "--send", serialize_message(good).hex(), "--repeat", "3")
    assert done.returncode == 0 and "sent 6" in done.stdout, done.stdout + done.stderr
    assert spin_until(executor, lambda: len(seen) == 3 and sim.loop.command is not None)
    assert all(data == serialize_message(good) for data in seen)   # never the client's bytes
    sim.diagnostics_callback()   # (its timer may have come first) the live view's refusals
    # (the sim's own subscription may miss a first sample while DDS matches it)
    assert sim.stats.rejected == {"malformed": 3} and 4 <= sim.stats.commands <= 6
    assert sim.loop.command == (7.0, 0.0)


def test_a_client_advertising_20000_channels_is_bounded(make_sim, executor, spin_until, ros_env,
                                                        monkeypatch):
    """20,000 channels in one advertise message kept the SDK's thread for
    over a minute (/proc/net/tcp re-read per channel, a status per channel from inside the
    SDK's callback: 2,575 'Already mutably borrowed'). Now: one look at /proc per client, at
    most MAX_CLIENT_CHANNELS kept, one status; the wrench channel still works."""
    pytest.importorskip("foxglove")
    pytest.importorskip("websockets")
    from vibro_ros.ros import live_view
    looks = []
    real = live_view.set_nodelay
    monkeypatch.setattr(live_view, "set_nodelay", lambda port: looks.append(port) or real(port))
    port = free_port()
    sim = make_sim(foxglove_port=port)
    done = []

    def client() -> None:
        done.append(foxglove_client(ros_env, port, "/wrench", "--channels", "20000",
                                    "--send", FOUR_BYTES.hex(), "--linger", "0.5"))
    import threading
    thread = threading.Thread(target=client)
    thread.start()
    assert spin_until(executor, lambda: not thread.is_alive(), timeout=120)
    thread.join()
    assert done[0].returncode == 0, done[0].stderr
    assert sim.live.channels_refused == 19_999     # all but the one on wrench, kept
    assert len(looks) == 1
    def taken() -> bool:      # (the diagnostics timer takes the live view's refusals too)
        sim.diagnostics_callback()
        return sim.stats.rejected == {"malformed": 1}
    assert spin_until(executor, taken)
