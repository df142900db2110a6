"""The installed ``sim`` as a subprocess with a params file, driven over DDS by test nodes."""

from __future__ import annotations

import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from simcheck import diagnostics_values, finish
from std_msgs.msg import UInt8

from vibro_ros.ros import convert
from vibro_ros.ros.drive_node import Drive

START_TIMEOUT = 30.0  # [s] wall: interpreter start, imports and DDS discovery on a busy box
NO_GENERATOR = {"excitation__x__amplitude": 0.0, "excitation__y__amplitude": 0.0}


def wait_for(executor, spin_until, probe, *topics, timeout=START_TIMEOUT):
    """Spin until every topic has delivered at least one message."""
    assert spin_until(executor, lambda: all(probe.received[t] for t in topics), timeout=timeout), (
        f"no messages on {[t for t in topics if not probe.received[t]]}")


def sim_seconds(msgs) -> list[float]:
    return [convert.stamp_to_ns(m.clock if isinstance(m, Clock) else m.header.stamp) * 1e-9 for m in msgs]


EXECUTORS = pytest.mark.parametrize("sim_executor", ["single", "events"])


@EXECUTORS
def test_sim_process_publishes_at_its_rates_and_is_driven_over_dds(
        ros_context, executor, probe, spin_until, sim_process, params_file, sim_executor):
    path = params_file(status_period=1.0, command_timeout=0.3, **NO_GENERATOR)
    proc = sim_process("--executor", sim_executor, "--ros-args", "--params-file", str(path))
    for topic, msg_type in (("odom", Odometry), ("contact", WrenchStamped), ("contact_mode", UInt8),
                            ("/clock", Clock), ("diagnostics", DiagnosticArray)):
        probe.listen(topic, msg_type)
    drive = Drive(context=ros_context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    executor.add_node(drive)
    try:
        wait_for(executor, spin_until, probe, "odom", "contact", "contact_mode", "/clock")
        first = {t: len(probe.received[t]) for t in ("odom", "contact", "contact_mode", "/clock")}
        start_wall = time.monotonic()
        start_sim = sim_seconds(probe.received["/clock"])[-1]
        assert spin_until(executor, lambda: sim_seconds(probe.received["/clock"])[-1] >= start_sim + 2.0,
                          timeout=START_TIMEOUT)
        assert spin_until(executor, lambda: probe.received["diagnostics"], timeout=START_TIMEOUT)
    finally:
        executor.remove_node(drive)
        drive.destroy_node()
    wall = time.monotonic() - start_wall
    # Rates: 100 Hz in sim time, and (at real-time factor 1) in wall time.
    for topic in ("odom", "contact", "contact_mode", "/clock"):
        count = len(probe.received[topic]) - first[topic]
        assert count / wall == pytest.approx(100.0, rel=0.1), topic
    for topic in ("odom", "/clock"):  # every publish instant, 10 ms apart, none lost
        stamps = sim_seconds(probe.received[topic])
        assert all(abs(b - a - 0.01) < 1e-9 for a, b in zip(stamps, stamps[1:])), topic
    assert wall == pytest.approx(2.0, rel=0.15)  # real-time factor 1
    # The drive node (generator off in the sim) walked it forward over DDS.
    assert drive.published > 100
    assert probe.received["odom"][-1].pose.pose.position.x > 0.15
    values = diagnostics_values(probe.received["diagnostics"][-1])
    assert values["commands_received"] != "0" and values["commands_rejected"] == "0"
    assert values["physics_rate"] == "1000.0"
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out
    assert "Traceback" not in out and "stopped at sim time" in out
    assert "travelled" in out and "RTF" in out  # the status line ran (status_period 1 s)


@EXECUTORS
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signals_end_the_sim_cleanly(executor, probe, spin_until, sim_process, sig, sim_executor):
    proc = sim_process("--executor", sim_executor)
    probe.listen("odom", Odometry)
    wait_for(executor, spin_until, probe, "odom")
    rc, out = finish(proc, sig)
    assert rc == 0, out
    assert "Traceback" not in out and "stopped at sim time" in out


def test_duration_run_as_fast_as_possible_exits_by_itself(sim_process):
    proc = sim_process("--duration", "2.0", "--real-time-factor", "0")
    rc, out = finish(proc, None)
    assert rc == 0, out
    assert "stopped at sim time 2.000 s" in out and "as fast as possible" in out


@pytest.mark.parametrize("params, message", [
    ({"m1": -1.0}, "'m1'"),
    ({"m2": 1.0}, "unknown parameter(s) ['m2']"),
    ({"k1": 0.0}, "no stable rest state"),
    ({"publish_rate": 2000.0}, "exceeds 'physics_rate'"),
])
def test_bad_params_file_is_refused_with_the_reason(sim_process, params_file, params, message):
    proc = sim_process("--duration", "1", "--ros-args", "--params-file", str(params_file(**params)))
    rc, out = finish(proc, None)
    assert rc == 2, out
    assert message in out and "Traceback" not in out


def test_help(sim_process):
    rc, out = finish(sim_process("--help"), None)
    assert rc == 0 and "--duration SEC" in out and "--real-time-factor" in out


def test_flood_of_commands_keeps_the_physics_rate(executor, probe, spin_until, wait_matched, sim_process):
    """10 000 wrench messages as fast as possible: sim time keeps pace with the wall clock,
    every publish instant arrives, no sim time is dropped, and the step counter is
    sim time x physics rate."""
    proc = sim_process("--ros-args", "-p", "excitation.x.amplitude:=0.0", "-p", "excitation.y.amplitude:=0.0")
    probe.listen("/clock", Clock)
    probe.listen("diagnostics", DiagnosticArray)
    pub = probe.create_publisher(WrenchStamped, "wrench", 10)
    wait_for(executor, spin_until, probe, "/clock", "diagnostics")
    assert wait_matched(executor, pub)
    before = diagnostics_values(probe.received["diagnostics"][-1])
    clock0 = sim_seconds(probe.received["/clock"])[-1]
    msg = convert.force_to_wrench((10.0, 0.0), 0)
    for k in range(10_000):
        msg.wrench.force.x = 10.0 + (k % 7)
        pub.publish(msg)
    flooded = time.monotonic()
    msg.wrench.force.x = 42.0
    pub.publish(msg)
    # Measure over at least 1.5 s of wall time after the flood began.
    assert spin_until(executor, lambda: time.monotonic() > flooded + 1.0
                      and probe.received["diagnostics"]
                      and convert.stamp_to_ns(probe.received["diagnostics"][-1].header.stamp) * 1e-9
                      > clock0 + 1.5, timeout=START_TIMEOUT)
    values = diagnostics_values(probe.received["diagnostics"][-1])
    # Sim time over the node's own wall clock, from a report before the flood to one after.
    sim, wall = (float(values[k]) - float(before[k]) for k in ("sim_time", "wall_time"))
    assert wall > 1.5 and sim / wall == pytest.approx(1.0, abs=0.03), (sim, wall)
    stamps = sim_seconds(probe.received["/clock"])
    assert all(abs(b - a - 0.01) < 1e-9 for a, b in zip(stamps, stamps[1:]))  # none missing
    assert int(values["steps"]) == round(float(values["sim_time"]) * 1000.0)
    # No sim time given up. (Deadline misses, step_overruns, are not asserted: on a shared
    # 2-core box the scheduler alone can hold a process for tens of ms; bench/bench_node.py
    # measures them on a quiet machine.)
    assert float(values["dropped_time"]) == 0.0
    assert int(values["commands_received"]) > 0 and values["commands_rejected"] == "0"
    assert values["watchdog_timeouts"] == "1"  # only after the flood ended
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out
