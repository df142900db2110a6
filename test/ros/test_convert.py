"""convert.py: State -> messages and wrench commands -> forces, without DDS."""

from __future__ import annotations

import dataclasses
import math

import pytest
from rclpy.serialization import serialize_message
from geometry_msgs.msg import WrenchStamped

from vibro_ros.config import load_scenario
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import convert
from simcheck import REPO_ROOT


@pytest.fixture(scope="module")
def run():
    """(params, geometry, a walking state after 1.237 s of the default scenario)."""
    params = load_scenario(REPO_ROOT / "config" / "default.yaml").params
    stepper = Stepper(params)
    for _ in range(1237):
        state = stepper.step((20.0, -5.0))
    return params, rest_geometry(params), state


def test_stamp_round_trip():
    for ns in (0, 1, 999_999_999, 1_000_000_000, 1_234_567_890_123):
        stamp = convert.to_stamp(ns)
        assert 0 <= stamp.nanosec < 1_000_000_000
        assert convert.stamp_to_ns(stamp) == ns
    assert convert.clock(2_500_000_000).clock.sec == 2


def test_frame_names_follow_the_namespace():
    assert convert.frame_names("/") == ("odom", "base_link")
    assert convert.frame_names("") == ("odom", "base_link")
    assert convert.frame_names("/robot1") == ("robot1/odom", "robot1/base_link")
    assert convert.frame_names("/fleet/r2") == ("fleet/r2/odom", "fleet/r2/base_link")


def test_odometry_maps_paper_y_to_ros_z(run):
    _, geo, s = run
    odom = convert.odometry(s, 1_237_000_000, geo)
    assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
    assert convert.stamp_to_ns(odom.header.stamp) == 1_237_000_000
    p, v = odom.pose.pose.position, odom.twist.twist.linear
    assert (p.x, p.y, p.z) == (s.x, 0.0, geo.h + s.y)
    assert (v.x, v.y, v.z) == (s.vx, 0.0, s.vy)
    q = odom.pose.pose.orientation
    assert (q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.0, 1.0)
    tf = convert.transform(s, 7, geo)
    assert (tf.transform.translation.x, tf.transform.translation.z) == (p.x, p.z)
    assert tf.transform.rotation.w == 1.0


def test_builders_fill_the_message_they_are_given(run):
    _, geo, s = run
    out = convert.odometry(s, 0, geo)
    again = convert.odometry(dataclasses.replace(s, x=5.0), 10, geo, out, "r/odom", "r/base_link")
    assert again is out
    assert out.pose.pose.position.x == 5.0 and out.header.stamp.nanosec == 10
    assert (out.header.frame_id, out.child_frame_id) == ("r/odom", "r/base_link")
    markers = convert.markers(s, 0, geo)
    assert convert.markers(s, 5, geo, markers) is markers


def test_contact_and_friction_state(run):
    _, _, s = run
    wrench = convert.contact(s, 3, frame_id="r/odom")
    assert wrench.header.frame_id == "r/odom"
    assert (wrench.wrench.force.x, wrench.wrench.force.y, wrench.wrench.force.z) == (
        s.friction_force, 0.0, s.normal_force)
    assert s.normal_force > 0
    joint = convert.friction_state(s, 3)
    assert list(joint.name) == ["feet_slide"]
    assert (joint.position[0], joint.velocity[0], joint.effort[0]) == (s.feet_x, s.feet_vx, s.friction_force)
    assert convert.contact_mode(s).data == int(s.mode)


def test_contact_is_zero_in_flight(run):
    _, _, s = run
    flying = dataclasses.replace(s, mode=Mode.FLIGHT, normal_force=0.0, friction_force=0.0)
    wrench = convert.contact(flying, 0)
    assert (wrench.wrench.force.x, wrench.wrench.force.z) == (0.0, 0.0)
    assert convert.contact_mode(flying).data == 3


def test_markers_draw_the_model_geometry(run):
    """The leg lines join the hinges to D with exactly the model's leg lengths."""
    _, geo, s = run
    array = convert.markers(s, 42, geo, frame_id="odom")
    assert [m.id for m in array.markers] == list(range(5))
    body, leg1, leg2, feet, ground = array.markers
    assert all(m.header.frame_id == "odom" and m.header.stamp.nanosec == 42 for m in array.markers)
    assert (body.pose.position.x, body.pose.position.z) == (s.x, geo.h + s.y)
    for leg, length in ((leg1, s.leg_lengths[0]), (leg2, s.leg_lengths[1])):
        a, d = leg.points
        assert (d.x, d.z) == (s.x, geo.h + s.y)
        assert a.z == pytest.approx(s.feet_z)
        assert math.hypot(d.x - a.x, d.z - a.z) == pytest.approx(length, rel=1e-9)
    assert feet.pose.position.x == pytest.approx(s.feet_x - 0.5 * (geo.a0x + geo.b0x))
    assert abs(ground.pose.position.x - s.x) <= convert.GROUND_TILE / 2


def good_wrench(fx=10.0, fz=-3.0) -> WrenchStamped:
    msg = WrenchStamped()
    msg.wrench.force.x, msg.wrench.force.z = fx, fz
    return msg


def test_a_planar_wrench_is_accepted():
    force, reason = convert.wrench_to_force(good_wrench(), max_force=100.0)
    assert force == (10.0, -3.0) and reason == ""
    msg = good_wrench()
    msg.wrench.torque.y = 0.5 * convert.NON_PLANAR_TOLERANCE  # rounding noise is tolerated
    assert convert.wrench_to_force(msg, 100.0)[0] == (10.0, -3.0)


@pytest.mark.parametrize("field, value, kind", [
    ("force.x", math.nan, "non-finite"),
    ("force.z", math.inf, "non-finite"),
    ("torque.z", -math.inf, "non-finite"),
    ("force.y", math.nan, "non-finite"),
    ("force.x", 80.0, "too large"),       # |(80, -3)| > 50 N
    ("force.y", 1.0, "non-planar"),
    ("torque.x", 0.1, "non-planar"),
    ("torque.y", -2.0, "non-planar"),
    ("torque.z", 1e-3, "non-planar"),
])
def test_bad_wrenches_are_refused_with_a_reason(field, value, kind):
    msg = good_wrench()
    part, _, axis = field.partition(".")
    setattr(getattr(msg.wrench, part), axis, value)
    force, reason = convert.wrench_to_force(msg, max_force=50.0)
    assert force is None
    assert reason.partition(":")[0] == kind
    if kind != "too large":
        assert field in reason or kind == "non-finite"


def test_an_oversize_wrench_is_refused_from_its_length_and_a_normal_one_read():
    msg = good_wrench()
    msg.header.frame_id = "base_link"
    got, reason = convert.wrench_from_cdr(serialize_message(msg))
    assert reason == "" and got.header.frame_id == "base_link" and got.wrench.force.x == 10.0
    msg.header.frame_id = "f" * convert.MAX_COMMAND_BYTES     # a 64 kB flood in small
    data = serialize_message(msg)
    got, reason = convert.wrench_from_cdr(data)
    assert got is None and reason.partition(":")[0] == convert.REJECT_OVERSIZE
    assert str(len(data)) in reason


def test_force_to_wrench_round_trip():
    msg = convert.force_to_wrench((12.5, -7.0), 1_500_000_000)
    assert msg.header.frame_id == "base_link" and msg.header.stamp.sec == 1
    assert convert.wrench_to_force(msg, 100.0) == ((12.5, -7.0), "")


@pytest.mark.parametrize("data", [b"\x00\x01\x00\x00", b"", b"\x00", b"\x00\x01\x00\x00" + b"\xff" * 60,
                                  b"\x7fELF" + bytes(80), "not bytes"])
def test_a_malformed_wrench_is_refused_never_raised(data):
    """The four bytes 00 01 00 00 made deserialize_message raise RMWError,
    which ended the sim; every malformed input is now a refusal of kind malformed."""
    got, reason = convert.wrench_from_cdr(data)
    assert got is None and reason.partition(":")[0] == convert.REJECT_MALFORMED
    assert convert.REJECT_MALFORMED in convert.REJECT_KINDS
