"""Several robots on one clock: a fleet of sims in one process, stamps equal to /clock, pause
and reset per robot; in-process with 2 and 10 robots, and the installed ``fleet`` over DDS."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from simcheck import finish
from std_srvs.srv import SetBool, Trigger

from vibro_ros.ros import convert
from vibro_ros.ros.fleet import MAX_ROBOTS
from vibro_ros.ros.stepping import CHUNK_STEPS

START_TIMEOUT = 30.0  # [s] wall: interpreter start, imports and DDS discovery on a busy box
# Namespaces of this run's own: another test run on the same ROS domain may have a /robot1.
PREFIX = f"fleet{os.getpid()}_r"


@pytest.mark.parametrize("count", [2, 10])
def test_fleet_robots_share_the_clock_and_pause_and_reset_alone(fleet, probe, executor, spin_until,
                                                              wait_matched, call_service, count):
    f = fleet(count, PREFIX)
    names = [r.get_namespace() for r in f.robots]
    assert names == [f"/{PREFIX}{i}" for i in range(1, count + 1)]
    subs = [probe.listen("/clock", Clock)] + [probe.listen(f"{ns}/odom", Odometry) for ns in names]
    for sub in subs:
        assert wait_matched(executor, sub)
    publishing_clock = [ns for ns in names if "/clock" in {
        topic for topic, _ in probe.get_publisher_names_and_types_by_node("vibro_sim", ns)}]
    assert publishing_clock == []                         # the fleet node publishes it
    assert "/clock" in {topic for topic, _ in
                        probe.get_publisher_names_and_types_by_node("vibro_fleet", "/")}
    f.advance_to(200)
    pause = call_service(probe, SetBool, f"{names[1]}/vibro_sim/pause", SetBool.Request(data=True))
    assert pause.success
    frozen = f.robots[1].stepper.state
    f.advance_to(400)
    assert call_service(probe, Trigger, f"{names[0]}/vibro_sim/reset", Trigger.Request()).success
    f.advance_to(500)
    got = probe.received
    assert spin_until(executor, lambda: all(len(got[t]) == 50 for t in ["/clock"] + [
        f"{ns}/odom" for ns in names]))
    clock = [convert.stamp_to_ns(m.clock) for m in got["/clock"]]
    assert clock == [10_000_000 * (k + 1) for k in range(50)]
    for ns in names:  # every robot's stamps are the fleet's /clock, paused or not
        assert [convert.stamp_to_ns(m.header.stamp) for m in got[f"{ns}/odom"]] == clock, ns
    # Robot 2 stood still from its pause at 0.2 s on; robot 1 restarted from rest (generator
    # phase included) at 0.4 s, so 0.1 s later it is where an undisturbed robot is at 0.1 s.
    robot2 = got[f"{names[1]}/odom"]
    assert frozen.x > 0.0 and robot2[19].pose.pose.position.x == frozen.x
    assert all(m.pose.pose.position.x == frozen.x for m in robot2[20:])
    x = {ns: [m.pose.pose.position.x for m in got[f"{ns}/odom"]] for ns in names}
    undisturbed = x[names[0]][:40]
    assert x[names[0]][49] == undisturbed[9] and x[names[0]][49] < undisturbed[39]
    for ns in names[2:]:
        assert x[ns][:40] == undisturbed and x[ns][-1] > undisturbed[-1]

def test_a_fleet_tick_past_its_deadline_stops_with_the_robots_together(fleet):
    # A tick works at most TICK_BUDGET of wall time (a huge real-time factor must not keep
    # the executor from services): past the deadline, advance_to ends after one chunk (at
    # most CHUNK_STEPS, ending at the next publish instant, where /clock goes out).
    f = fleet(3, PREFIX)
    first = min(CHUNK_STEPS, 10)                       # 1 kHz physics, 100 Hz publishing
    f.advance_to(50 * CHUNK_STEPS, deadline=0.0)     # a deadline long past
    assert f.steps == first
    assert [r.stats.steps for r in f.robots] == [first] * 3
    f.advance_to(CHUNK_STEPS + 50)                     # no deadline: all the way
    assert [r.stats.steps for r in f.robots] == [CHUNK_STEPS + 50] * 3 and f.steps == 150


def test_fleet_process_stamps_agree_with_clock(executor, probe, spin_until, wait_matched, ros_env):
    script = Path(sys.executable).parent / "vibro-fleet"
    subs = [probe.listen("/clock", Clock), probe.listen(f"/{PREFIX}1/odom", Odometry),
            probe.listen(f"/{PREFIX}3/odom", Odometry)]
    proc = subprocess.Popen([str(script), "--robots", "3", "--prefix", PREFIX,
                             "--ros-args", "-p", "status_period:=0.0"],
                            env=ros_env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        for sub in subs:
            assert wait_matched(executor, sub, timeout=START_TIMEOUT)
        got = probe.received
        assert spin_until(executor, lambda: len(got[f"/{PREFIX}3/odom"]) >= 100,
                          timeout=START_TIMEOUT)
        # /clock goes out after the robots' topics of an instant: wait for the instants seen.
        seen = max(convert.stamp_to_ns(m.header.stamp) for t in (f"/{PREFIX}1/odom",
                   f"/{PREFIX}3/odom") for m in got[t])
        assert spin_until(executor, lambda: any(convert.stamp_to_ns(m.clock) >= seen
                                                for m in got["/clock"]))
    finally:
        rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out
    clock = {convert.stamp_to_ns(m.clock) for m in got["/clock"]}
    for topic in (f"/{PREFIX}1/odom", f"/{PREFIX}3/odom"):
        stamps = [convert.stamp_to_ns(m.header.stamp) for m in got[topic]]
        # Every robot publishes at the instants /clock announces, 10 ms apart, none lost.
        assert set(stamps) <= clock, topic
        assert all(b - a == 10_000_000 for a, b in zip(stamps, stamps[1:])), topic


def test_fleet_refuses_more_robots_than_its_cap_in_one_line(ros_env):
    script = Path(sys.executable).parent / "vibro-fleet"
    proc = subprocess.run([str(script), "--robots", str(MAX_ROBOTS + 1)], env=ros_env, text=True,
                          capture_output=True, timeout=START_TIMEOUT)
    assert proc.returncode == 2
    assert f"--robots must be 1..{MAX_ROBOTS}" in proc.stderr and proc.stdout == ""
    assert "Traceback" not in proc.stderr


def test_fleet_stops_on_a_signal_while_it_builds_its_robots(ros_env):
    # Building MAX_ROBOTS robots takes many seconds; a SIGINT after the first one ends the
    # start-up there (exit 0, no traceback), it is not ignored until all are built.
    script = Path(sys.executable).parent / "vibro-fleet"
    proc = subprocess.Popen([str(script), "--robots", str(MAX_ROBOTS), "--prefix", PREFIX,
                             "--ros-args", "-p", "status_period:=0.0"], env=ros_env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    lines = []
    try:
        for line in proc.stdout:            # each robot logs one "defaults from" line at start
            lines.append(line)
            if "defaults from" in line:
                break
    finally:
        rc, out = finish(proc, signal.SIGINT)
    out = "".join(lines) + out
    assert rc == 0, out
    assert "Traceback" not in out
    assert out.count("defaults from") < MAX_ROBOTS
