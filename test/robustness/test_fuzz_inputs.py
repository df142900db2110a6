"""Seeded fuzzing of every executable's message inputs: random bytes, mutated
serializations and extreme values (vibro_ros.testing.fuzz) into the sim's ``wrench``, the
live view's client messages, ``record``'s raw subscriptions and the speed controller's
``odom`` and ``cmd_vel``: no input raises, each is taken or refused and counted. In-process
(the callbacks themselves, thousands a second); the DDS path from another process is
test_fuzz_over_dds below."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
from geometry_msgs.msg import Twist, WrenchStamped
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from vibro_ros.control import ControlRanges, SpeedMap
from vibro_ros.recording.record_node import RecordNode, parse_args
from vibro_ros.recording.derive import stamp_reader
from vibro_ros.ros.sim_node import VibroSim
from vibro_ros.ros.speed_controller import SpeedController
from vibro_ros.ros.stepping import is_finite
from vibro_ros.sweep import natural_frequencies
from vibro_ros.testing import fuzz
from vibro_ros.ros import inbound

SEED = 22
# Cases per input (in-process): 5 inputs x 2400 + 2 x 1200 = 14,400, over 10,000 in all.
WRENCH_CASES = 2400
CLIENT_CASES = 2400
RECORD_CASES = 2400      # per recorded topic: odom, wrench (and /clock below)
CONTROLLER_CASES = 2400  # per input: odom, cmd_vel
REPO = Path(__file__).resolve().parents[2]


def test_the_cases_are_seeded_and_mixed():
    first = list(fuzz.cases(WrenchStamped, SEED, 300))
    assert first == list(fuzz.cases(WrenchStamped, SEED, 300))
    assert first != list(fuzz.cases(WrenchStamped, SEED + 1, 300))
    decoded = [inbound.decode(d, WrenchStamped, 1 << 20)[0] for d in first]
    malformed = sum(m is None for m in decoded)
    assert 50 < malformed < 250          # both kinds: refused bytes and messages that decode
    values = [m.wrench.force.x for m in decoded if m is not None]
    assert any(math.isnan(v) for v in values) and any(abs(v) == math.inf for v in values)


@pytest.fixture
def sim(ros_context):
    node = VibroSim(context=ros_context, run_timer=False,
                    parameter_overrides=[])
    yield node
    node.close()
    node.destroy_node()


def test_fuzzed_wrench_commands_never_raise_and_are_all_counted(sim):
    held = 0
    for i, data in enumerate(fuzz.cases(WrenchStamped, SEED, WRENCH_CASES)):
        sim.wrench_callback(data)
        held += sim.loop.command is not None
        if i % 100 == 0:
            sim.advance(0.002)    # the model takes whatever was accepted
            sim.loop.command = None
    stats = sim.stats
    assert stats.commands == WRENCH_CASES
    assert 0 < stats.rejected_total < WRENCH_CASES and held > 0
    assert stats.rejected["malformed"] > WRENCH_CASES // 10
    assert sim.fault is None and is_finite(sim.loop.last_state)


def test_fuzzed_foxglove_client_messages_never_pass_unchecked(sim, ros_context):
    pytest.importorskip("foxglove")
    from vibro_ros.ros.live_view import LiveView

    live = LiveView(sim, sim.outputs, port=0, host="127.0.0.1")
    published = []
    live._wrench = SimpleNamespace(publish=published.append)   # what would go on DDS
    client = SimpleNamespace(id=1)
    live.on_client_advertise(client, SimpleNamespace(id=3, topic=live.wrench_topic,
                                                     encoding="cdr"))
    try:
        for data in fuzz.cases(WrenchStamped, SEED + 1, CLIENT_CASES):
            live.on_message_data(client, 3, data)
    finally:
        live.close()
    refused = sum(live.take_rejected().values())
    assert refused + len(published) == CLIENT_CASES and refused > CLIENT_CASES // 10
    assert all(isinstance(m, WrenchStamped) for m in published)   # decoded, never raw bytes


def test_fuzzed_payloads_are_recorded_as_they_came(tmp_path, ros_context):
    """record's callback with fuzzed odom (it derives /tf and reads the stamp), wrench and
    /clock payloads: every one in the bag, byte for byte; the bag is whole."""
    bag = tmp_path / "bag"
    node = RecordNode(parse_args(["-o", str(bag), "/odom", "/wrench", "/clock"]),
                      context=ros_context)
    sent: dict[str, list[bytes]] = {}
    try:
        for topic, cls in (("/odom", Odometry), ("/wrench", WrenchStamped), ("/clock", Clock)):
            node.recorder.add_topic(topic, cls)
            stamp = stamp_reader(node.recorder.definitions, cls)
            cases = RECORD_CASES if topic != "/clock" else RECORD_CASES // 2
            sent[topic] = list(fuzz.cases(cls, SEED + 2, cases))
            for data in sent[topic]:
                node.message_callback(topic, stamp, lambda: 1, data, {"source_timestamp": 2})
    finally:
        node.close()
        node.destroy_node()
    got: dict[str, list[bytes]] = {}
    with (bag / "bag_0.mcap").open("rb") as f:
        for _, channel, message in make_reader(f, validate_crcs=True).iter_messages():
            got.setdefault(channel.topic, []).append(bytes(message.data))
    for topic, payloads in sent.items():
        assert got[topic] == payloads
    assert 0 < len(got["/tf"]) < len(sent["/odom"])   # derived from the odometry that is one
    assert sum(node.recorder.malformed().values()) > 0


@pytest.fixture(scope="module")
def small_map(default_params):
    omega2 = 2 * math.pi * natural_frequencies(default_params)[1]
    ranges = ControlRanges((0.9 * omega2,), (math.radians(30.0),), (math.pi / 2,), 600.0,
                           (default_params.m1 + default_params.foot_mass) * default_params.g, 9)
    return SpeedMap.compute(default_params, ranges)


def test_fuzzed_odom_and_cmd_vel_never_end_the_speed_controller(ros_context, small_map):
    """What rclpy hands the controller is a decoded message (DDS drops what does not decode
    for a typed subscription): every decodable fuzz case, and the extreme values."""
    controller = SpeedController(speed_map=small_map, context=ros_context)
    try:
        taken = {}
        for cls, callback in ((Twist, controller.cmd_vel_callback),
                              (Odometry, controller.odom_callback)):
            taken[cls] = 0
            for data in fuzz.cases(cls, SEED + 3, CONTROLLER_CASES):
                msg, _ = inbound.decode(data, cls, 1 << 20)
                if msg is not None:
                    callback(msg)
                    taken[cls] += 1
        c = controller.counters
        assert c.commands == taken[Twist] and c.odom == taken[Odometry]
        assert c.commands_refused > 0 and c.odom_refused > 0
        assert math.isfinite(controller.target)
        assert all(math.isfinite(v) for v in controller.plan.gait.parameters().values())
    finally:
        controller.destroy_node()


def test_a_nan_odometry_is_ignored_and_counted(ros_context, small_map):
    """One odom with a NaN position ended the controller (ValueError)."""
    controller = SpeedController(speed_map=small_map, context=ros_context)
    try:
        msg = Odometry()
        msg.pose.pose.position.x = math.nan
        controller.odom_callback(msg)
        msg.pose.pose.position.x = 1e308
        controller.odom_callback(msg)
        assert controller.counters.odom == 2 and controller.counters.odom_refused == 2
        values = {kv.key: kv.value for kv in controller_status(controller).values}
        assert values["odom_refused"] == "2"
    finally:
        controller.destroy_node()


def controller_status(controller):
    from vibro_ros.ros.speed_report import diagnostic_status
    return diagnostic_status(controller.snapshot(), name="x", hardware_id="y")


FUZZER = REPO / "scripts" / "campaign_fuzz.py"
DDS_CASES = 300          # per topic over DDS: 4 topics, 1,200 payloads
START_TIMEOUT = 60.0     # [s] wall


def rclpy_node(name: str, context):
    from rclpy.node import Node
    return Node(name, context=context)


def installed(name: str, module: str) -> list[str]:
    script = Path(sys.executable).parent / name
    return [str(script)] if script.is_file() else [sys.executable, "-m", module]


def test_fuzz_over_dds_from_another_process(tmp_path, ros_env, small_map, ros_context):
    """The same kinds of payloads, published raw by another process on the sim's wrench, the
    controller's cmd_vel and odom, and two topics a recorder records: every executable runs
    on and stops cleanly on SIGINT (exit 0, no traceback)."""
    import signal
    map_csv = tmp_path / "map.csv"
    small_map.save(map_csv)
    bag = tmp_path / "bag"
    procs = {
        "sim": subprocess.Popen([*installed("vibro-sim", "vibro_ros.ros.sim_node"),
                                 "--ros-args", "-p", "status_period:=0.0"], env=ros_env,
                                text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT),
        "controller": subprocess.Popen(
            [*installed("vibro-speed-controller", "vibro_ros.ros.speed_controller"),
             "--ros-args", "-p", f"speed_map:={map_csv}", "-r", "odom:=/fuzz/odom"],
            env=ros_env, text=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT),
        "record": subprocess.Popen(
            [*installed("vibro-record", "vibro_ros.recording.record_node"), "-o", str(bag),
             "/fuzz/odom", "/wrench"], env=ros_env, text=True, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT)}
    try:
        # the sim is up (its diagnostics come) before the hostile payloads go out
        from rclpy.executors import SingleThreadedExecutor
        from diagnostic_msgs.msg import DiagnosticArray
        from vibro_ros.testing.lockstep import spin_until
        probe = rclpy_node("fuzz_probe", ros_context)
        seen = []
        probe.create_subscription(DiagnosticArray, "/diagnostics", seen.append, 10)
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(probe)
        assert spin_until(executor, lambda: any(
            m.status[0].name.endswith("vibro_sim: simulation") for m in seen), START_TIMEOUT)
        executor.remove_node(probe)
        probe.destroy_node()
        # (@2: the recorder subscribes once it sees the fuzzer's publisher, with its QoS, so
        # the payloads must wait for it as well as for the sim and the controller)
        fuzzer = subprocess.run(
            [sys.executable, str(FUZZER), "--seed", str(SEED), "--cases", str(DDS_CASES),
             "--wait", str(START_TIMEOUT), "/wrench=geometry_msgs/msg/WrenchStamped@2",
             "/cmd_vel=geometry_msgs/msg/Twist", "/fuzz/odom=nav_msgs/msg/Odometry@2"],
            env=ros_env, capture_output=True, text=True, timeout=300)
        assert fuzzer.returncode == 0, fuzzer.stderr
        sent = int(fuzzer.stdout.split("sent ")[1].split()[0])
        assert sent > 3 * DDS_CASES * 0.8, fuzzer.stdout   # (rmw refuses some, empty ones)
        running = {name: p.poll() is None for name, p in procs.items()}
        assert all(running.values()), running
    finally:
        outs = {}
        for name, proc in procs.items():
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            try:
                outs[name] = proc.communicate(timeout=START_TIMEOUT)[0]
            except subprocess.TimeoutExpired:
                proc.kill()
                outs[name] = proc.communicate()[0]
    for name, proc in procs.items():
        assert proc.returncode == 0 and "Traceback" not in outs[name], (name, outs[name][-2000:])
    assert "malformed, recorded as they came" in outs["record"]
    assert "rejected wrench command" in outs["sim"]
