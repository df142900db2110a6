"""The sim node in-process: one executor holds the sim and a probe (or driver) node, and
sim time is stepped as fast as possible with ``advance`` (or the timer at factor 0)."""

from __future__ import annotations

import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import DescribeParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from simcheck import REPO_ROOT, diagnostics_values
from std_msgs.msg import UInt8
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from vibro_ros.config import load_scenario
from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import convert
from vibro_ros.ros.drive_node import Drive

NO_GENERATOR = {"excitation__x__amplitude": 0.0, "excitation__y__amplitude": 0.0}
RIGID_FEET = {"foot_mass": 0.0, "body_clearance": 0.14}   # the paper's feet, no floor in reach
PUSH = 300.0   # [N] forward: above the static friction limit mu_s*m1*g = 176.6 N


def reference(force_schedule, seconds: float, changes: dict | None = None, **excitation):
    """States of a plain Stepper on the default scenario (with ``changes``), one per 1 ms
    step; ``force_schedule(step_index) -> (fx, fy)``."""
    params = load_scenario(REPO_ROOT / "config" / "default.yaml").params.replace(**(changes or {}))
    if excitation:
        params = params.with_excitation(**excitation)
    stepper = Stepper(params, period=0.001)
    return [stepper.step(force_schedule(k)) for k in range(round(seconds * 1000))]


def connect(executor, wait_matched, probe, *topics):
    """A wrench publisher on the probe and listeners for ``topics`` (name, type), all matched."""
    subs = [probe.listen(name, msg_type) for name, msg_type in topics]
    pub = probe.create_publisher(WrenchStamped, "wrench", 10)
    assert wait_matched(executor, pub)
    for sub in subs:
        assert wait_matched(executor, sub)
    return pub


def send(executor, spin_until, sim, pub, *messages):
    """Publish ``messages`` and spin until the sim has received all of them."""
    before = sim.stats.commands
    for msg in messages:
        pub.publish(msg)
    assert spin_until(executor, lambda: sim.stats.commands == before + len(messages))


def test_publishes_every_topic_at_publish_rate_with_sim_stamps(make_sim, probe, executor,
                                                              spin_until, wait_matched):
    sim = make_sim()
    topics = [("odom", Odometry), ("contact", WrenchStamped), ("friction_state", JointState),
              ("contact_mode", UInt8), ("robot_markers", MarkerArray), ("/clock", Clock)]
    connect(executor, wait_matched, probe, *topics)
    sim.advance(0.5)
    assert sim.stats.steps == 500 and sim.sim_time == 0.5
    assert spin_until(executor, lambda: all(len(probe.received[t]) == 50 for t, _ in topics))
    odom_ns = [convert.stamp_to_ns(m.header.stamp) for m in probe.received["odom"]]
    assert odom_ns == [10_000_000 * (k + 1) for k in range(50)]
    assert [convert.stamp_to_ns(m.clock) for m in probe.received["/clock"]] == odom_ns
    assert [convert.stamp_to_ns(m.header.stamp) for m in probe.received["contact"]] == odom_ns
    assert all(m.header.frame_id == "odom" and m.child_frame_id == "base_link"
               for m in probe.received["odom"])
    assert {m.data for m in probe.received["contact_mode"]} <= {0, 1, 2, 3}
    assert probe.received["odom"][-1].pose.pose.position.x > 0.03  # the generator walks it


def test_constant_wrench_accelerates_as_the_model_predicts(make_sim, probe, executor,
                                                           spin_until, wait_matched):
    """300 N forward, generator off, massless feet and the floor out of reach (the closed form
    needs both): the feet slip forward and the body accelerates at (F + friction)/m1,
    exactly as a Stepper given the same force."""
    sim = make_sim(command_timeout=10.0, **RIGID_FEET, **NO_GENERATOR)
    pub = connect(executor, wait_matched, probe, ("odom", Odometry), ("contact", WrenchStamped),
                  ("contact_mode", UInt8))
    send(executor, spin_until, sim, pub, convert.force_to_wrench((PUSH, 0.0), 0))
    sim.advance(0.4)
    got = probe.received
    assert spin_until(executor, lambda: all(len(got[t]) == 40 for t in ("odom", "contact", "contact_mode")))
    assert sim.fault is None
    expected = reference(lambda k: (PUSH, 0.0), 0.4, RIGID_FEET, x_amplitude=0.0, y_amplitude=0.0)
    for msg in got["odom"]:
        s = expected[convert.stamp_to_ns(msg.header.stamp) // 1_000_000 - 1]
        assert msg.pose.pose.position.x == s.x and msg.twist.twist.linear.x == s.vx
        assert msg.pose.pose.position.z == pytest.approx(sim.geometry.h + s.y, abs=1e-12)
    assert all(m.data == 1 for m in got["contact_mode"][5:])  # SLIP_FORWARD after ~45 ms of stick
    v = [m.twist.twist.linear.x for m in got["odom"]]
    accel = [(PUSH + c.wrench.force.x) / 30.0 for c in got["contact"]]
    assert all(b > a for a, b in zip(v, v[1:]))
    for k in range(5, 39):  # dv/dt over each 10 ms = mean of (F + T)/m1 at its ends
        assert (v[k + 1] - v[k]) / 0.01 == pytest.approx(0.5 * (accel[k] + accel[k + 1]), rel=0.03)
    assert all(c.wrench.force.x == pytest.approx(-0.5 * c.wrench.force.z) for c in got["contact"][5:])


def test_watchdog_drops_a_stale_command(make_sim, probe, executor, spin_until, wait_matched):
    sim = make_sim(command_timeout=0.2, **NO_GENERATOR)
    pub = connect(executor, wait_matched, probe)
    send(executor, spin_until, sim, pub, convert.force_to_wrench((PUSH, 0.0), 0))
    sim.advance(0.1)
    assert sim.stepper.state.external_force == (PUSH, 0.0) and sim.stats.watchdog_timeouts == 0
    sim.advance(0.3)
    assert sim.stepper.state.external_force == (0.0, 0.0) and sim.stats.watchdog_timeouts == 1
    # Exactly command_timeout (200 steps) of force, then none.
    expected = reference(lambda k: (PUSH, 0.0) if k < 200 else (0.0, 0.0), 0.4,
                         x_amplitude=0.0, y_amplitude=0.0)
    assert sim.stepper.state.x == expected[-1].x
    # A fresh command re-arms it.
    send(executor, spin_until, sim, pub, convert.force_to_wrench((50.0, 10.0), 0))
    sim.advance(0.1)
    assert sim.stepper.state.external_force == (50.0, 10.0)


def test_reset_returns_to_rest_and_sim_time_keeps_running(make_sim, probe, executor, spin_until,
                                                         wait_matched, call_service):
    sim = make_sim()
    connect(executor, wait_matched, probe, ("odom", Odometry))
    sim.advance(2.0)
    travelled = sim.stepper.state.x
    assert travelled > 0.2
    response = call_service(probe, Trigger, "/vibro_sim/reset", Trigger.Request())
    assert response.success and "2.000000" in response.message
    assert sim.stepper.state.x == 0.0 and sim.stepper.state.vx == 0.0
    assert sim.sim_time == 2.0 and sim.distance == travelled
    sim.advance(0.01)
    assert spin_until(executor, lambda: len(probe.received["odom"]) == 201)
    last = probe.received["odom"][-1]
    assert convert.stamp_to_ns(last.header.stamp) == 2_010_000_000  # monotonic
    assert abs(last.pose.pose.position.x) < 1e-3
    assert sim.stats.resets == 1


def test_pause_stops_sim_time_and_resume_continues(make_sim, probe, executor, spin_until,
                                                   call_service):
    sim = make_sim(run_timer=True, real_time_factor=0.0)
    assert spin_until(executor, lambda: sim.sim_time >= 0.2)
    response = call_service(probe, SetBool, "/vibro_sim/pause", SetBool.Request(data=True))
    assert response.success and response.message.startswith("paused")
    steps = sim.stats.steps
    for _ in range(30):  # the timer stays ready at factor 0: nothing may step meanwhile
        executor.spin_once(timeout_sec=0.002)
    assert sim.stats.steps == steps and sim.paused
    response = call_service(probe, SetBool, "/vibro_sim/pause", SetBool.Request(data=False))
    assert response.success and response.message.startswith("running")
    assert spin_until(executor, lambda: sim.stats.steps >= steps + 100)


BAD_WRENCHES = [
    ("non-finite", "force", "x", math.nan),
    ("non-finite", "force", "z", math.inf),
    ("non-finite", "torque", "y", -math.inf),
    ("too large", "force", "x", 501.0),
    ("non-planar", "force", "y", 1.0),
    ("non-planar", "torque", "x", 0.5),
    ("non-planar", "torque", "y", -0.5),
    ("non-planar", "torque", "z", 2.0),
]


def test_bad_wrenches_are_refused_counted_and_never_applied(make_sim, probe, executor,
                                                            spin_until, wait_matched):
    sim = make_sim(max_force=500.0, command_timeout=10.0, **NO_GENERATOR)
    pub = connect(executor, wait_matched, probe, ("odom", Odometry), ("diagnostics", DiagnosticArray))
    send(executor, spin_until, sim, pub, convert.force_to_wrench((100.0, 0.0), 0))
    bad = []
    for _, part, axis, value in BAD_WRENCHES:
        msg = convert.force_to_wrench((100.0, 0.0), 0)
        setattr(getattr(msg.wrench, part), axis, value)
        bad.append(msg)
    send(executor, spin_until, sim, pub, *bad)
    kinds = [kind for kind, *_ in BAD_WRENCHES]
    assert sim.stats.rejected == {k: kinds.count(k) for k in set(kinds)}
    sim.advance(0.1)  # still running, still applying the last good command
    assert sim.stepper.state.external_force == (100.0, 0.0)
    assert spin_until(executor, lambda: len(probe.received["odom"]) == 10)
    sim.diagnostics_callback()
    assert spin_until(executor, lambda: probe.received["diagnostics"])
    status = probe.received["diagnostics"][-1].status[0]
    values = diagnostics_values(probe.received["diagnostics"][-1])
    assert status.level == DiagnosticStatus.WARN and "8 commands rejected" in status.message
    assert values["commands_received"] == "9" and values["commands_rejected"] == "8"
    assert values["rejected_non_finite"] == "3" and values["rejected_too_large"] == "1"
    assert values["rejected_non_planar"] == "4" and values["command_active"] == "True"


def test_excitation_changes_at_run_time(make_sim, executor):
    sim = make_sim()
    results = sim.set_parameters([Parameter("excitation.x.amplitude", value=0.0),
                                  Parameter("excitation.y.omega", value=25)])  # int accepted
    assert all(r.successful for r in results)
    ex = sim.stepper.params.excitation
    assert ex.x.amplitude == 0.0 and ex.y.omega == 25.0 and ex.y.amplitude == 100.0
    assert sim.get_parameter("excitation.y.omega").value == 25.0
    result = sim.set_parameters_atomically([Parameter("max_force", value=50.0),
                                            Parameter("command_timeout", value=0.05)])
    assert result.successful
    assert (sim.settings.max_force, sim.settings.command_timeout) == (50.0, 0.05)
    assert sim.stats.refused_parameters == 0


BAD_PARAMETERS = [
    ("m1", 40.0, "read-only"),
    ("k1", 5000.0, "read-only"),
    ("physics_rate", 500.0, "read-only"),
    ("publish_clock", False, "read-only"),
    ("excitation.x.omega", -1.0, "range"),
    ("excitation.x.amplitude", math.nan, "finite"),
    ("excitation.y.phase", "fast", "type"),
    ("real_time_factor", -1.0, "range"),
    ("command_timeout", 0.0, "range"),
    ("max_force", math.inf, "range"),
    ("max_force", 1e308, "range"),
    ("max_force", 5e5, "more than the model can integrate"),
    ("excitation.x.omega", 1e308, "range"),
    ("excitation.y.phase", 1e300, "range"),
    ("excitation.y.offset", 1e200, "more than the model can integrate"),
    ("status_period", 1e-9, "must be 0 (off) or >= 0.1 s"),
    ("real_time_factor", 1e7, "range"),
    ("no_such_parameter", 1.0, "no parameter(s) ['no_such_parameter']"),
]


def test_bad_parameter_sets_are_refused_with_the_reason(make_sim, probe, executor, call_service):
    sim = make_sim()
    before = dict(sim._flat)
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()
                                                for name, value, _ in BAD_PARAMETERS])
    response = call_service(probe, SetParameters, "/vibro_sim/set_parameters", request)
    assert len(response.results) == len(BAD_PARAMETERS)
    for (name, value, why), result in zip(BAD_PARAMETERS, response.results):
        assert not result.successful, name
        assert why.lower() in result.reason.lower(), (name, result.reason)
    assert sim.stats.refused_parameters == len(BAD_PARAMETERS)
    assert sim._flat == before
    assert sim.get_parameter("m1").value == 30.0
    assert sim.stepper.params.excitation.x.omega == 30.0
    sim.advance(0.05)  # still running
    assert sim.stats.steps == 50


def test_two_sims_in_namespaces_side_by_side(make_sim, probe, executor, spin_until, wait_matched):
    robot1 = make_sim(namespace="/robot1", command_timeout=10.0, **NO_GENERATOR)
    robot2 = make_sim(namespace="/robot2", publish_clock=False, **NO_GENERATOR)
    for name in ("/robot1/odom", "/robot2/odom"):
        probe.listen(name, Odometry)
    pub = probe.create_publisher(WrenchStamped, "/robot1/wrench", 10)
    assert wait_matched(executor, pub)
    send(executor, spin_until, robot1, pub, convert.force_to_wrench((PUSH, 0.0), 0))
    robot1.advance(0.3)
    robot2.advance(0.3)
    got = probe.received
    assert spin_until(executor, lambda: len(got["/robot1/odom"]) == 30 and len(got["/robot2/odom"]) == 30)
    assert robot2.stats.commands == 0
    one, two = got["/robot1/odom"][-1], got["/robot2/odom"][-1]
    assert (one.header.frame_id, one.child_frame_id) == ("robot1/odom", "robot1/base_link")
    assert (two.header.frame_id, two.child_frame_id) == ("robot2/odom", "robot2/base_link")
    assert one.pose.pose.position.x > 0.2 and two.pose.pose.position.x == 0.0
    assert "/clock" not in {topic for topic, _ in robot2.get_publisher_names_and_types_by_node(
        "vibro_sim", "/robot2")}


def test_driver_node_walks_the_sim_on_sim_time(ros_context, make_sim, executor, spin_until):
    """The README example in one executor: generator off, the drive node on /clock."""
    sim = make_sim(run_timer=True, real_time_factor=0.0, **NO_GENERATOR)
    drive = Drive(context=ros_context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    executor.add_node(drive)
    try:
        assert spin_until(executor, lambda: sim.sim_time >= 3.0, timeout=60.0)
        # The drive's timer runs on /clock: at factor 0 it samples every 10-20 ms of sim time.
        assert drive.published >= 140 and sim.stats.rejected_total == 0
        assert sim.stats.commands >= 140 and sim.stats.watchdog_timeouts == 0
        # The built-in generator makes it walk ~0.5 m in 3 s; so does the same force from outside.
        built_in = reference(lambda k: (0.0, 0.0), 3.0)[-1].x
        assert sim.distance == pytest.approx(built_in, rel=0.25)
    finally:
        executor.remove_node(drive)
        drive.destroy_node()


def test_published_bytes_are_the_messages(make_sim):
    """The sim publishes CDR bytes from the recorder's encoders: they decode to its messages."""
    sim = make_sim()
    sim.advance(0.37)
    outputs = sim.outputs
    assert set(outputs.encoders) == set(outputs.messages) == set(outputs.publishers)
    for topic, msg in outputs.messages.items():
        data = outputs.encoders[topic](msg)
        # (compared through rclpy's own round trip: float32 fields such as colours round)
        expected = deserialize_message(serialize_message(msg), type(msg))
        assert deserialize_message(data, type(msg)) == expected, topic


def test_real_time_factor_changes_at_run_time(make_sim, executor, spin_until):
    """From as fast as possible to real time and back, while the timer runs."""
    sim = make_sim(run_timer=True, real_time_factor=0.0)
    assert spin_until(executor, lambda: sim.sim_time >= 1.0)
    assert sim.set_parameters([Parameter("real_time_factor", value=1.0)])[0].successful
    start_sim, start_wall = sim.sim_time, time.monotonic()
    assert spin_until(executor, lambda: time.monotonic() - start_wall >= 0.5)
    paced = (sim.sim_time - start_sim) / (time.monotonic() - start_wall)
    assert 0.5 < paced < 1.3, paced   # a loaded CI box may stall it, never speed it up
    assert sim.set_parameters([Parameter("real_time_factor", value=0.0)])[0].successful
    before = sim.sim_time
    assert spin_until(executor, lambda: sim.sim_time >= before + 1.0)


def test_describe_states_the_constraints_between_parameters(make_sim, probe, call_service):
    make_sim()
    reply = call_service(probe, DescribeParameters, "/vibro_sim/describe_parameters",
                         DescribeParameters.Request(names=["mu_k", "publish_rate"]))
    mu_k, publish_rate = reply.descriptors
    assert mu_k.additional_constraints == "<= mu_s" and mu_k.description.endswith("<= mu_s")
    assert publish_rate.additional_constraints == "<= physics_rate"
