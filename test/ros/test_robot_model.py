"""The robot model over ROS: robot_description (URDF, latched), joint_states and the whole TF
tree, and the frame parameters. The URDF is read back with the standard library and turned
into transforms the way robot_state_publisher does (origin, then the joint's motion), so the
tree a viewer builds from robot_description + joint_states is checked against the sim's /tf,
and both against the hinge positions of the model's own markers."""

from __future__ import annotations

import dataclasses

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from vibro_ros.config import SimSettings
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import convert
from vibro_ros.ros.robot_model import (IMU_JOINT, IMU_LINK, JOINT_NAMES, Frames, joint_positions,
                                       robot_model, urdf)

TOLERANCE = 1e-9  # [m] the transforms are computed in float64 from the same state


def pitch_matrix(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def quaternion_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def floats(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split()])


def urdf_tree(text: str, positions: dict[str, float]) -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """child link -> (parent, rotation, translation) from URDF XML and joint positions, as
    robot_state_publisher computes them (only pitch rotations occur in this robot)."""
    root = ET.fromstring(text)
    out = {}
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        roll, pitch, yaw = floats(origin.get("rpy"))
        assert roll == 0.0 and yaw == 0.0
        rotation, translation = pitch_matrix(pitch), floats(origin.get("xyz"))
        if joint.get("type") == "fixed":   # the IMU: no motion, not in joint_states
            out[joint.find("child").get("link")] = (joint.find("parent").get("link"), rotation,
                                                    translation)
            continue
        axis = floats(joint.find("axis").get("xyz"))
        q = positions[joint.get("name")]
        if joint.get("type") == "revolute":
            assert list(axis) == [0.0, 1.0, 0.0]
            rotation = rotation @ pitch_matrix(q)
        else:
            assert joint.get("type") == "prismatic"
            translation = translation + rotation @ (axis * q)
        out[joint.find("child").get("link")] = (joint.find("parent").get("link"), rotation, translation)
    return out


def in_odom(tree: dict, base_pose, link: str) -> tuple[np.ndarray, np.ndarray]:
    """Rotation and position of ``link`` in odom, given odom -> base as (rotation, translation)."""
    chain = []
    while link in tree:
        parent, rotation, translation = tree[link]
        chain.append((rotation, translation))
        link = parent
    rotation, position = base_pose
    for r, t in reversed(chain):
        position = position + rotation @ t
        rotation = rotation @ r
    return rotation, position


def test_urdf_is_a_tree_of_the_body_legs_and_feet(default_params):
    text = urdf(robot_model(default_params), Frames("robot1/"))
    root = ET.fromstring(text)
    links = {link.get("name") for link in root.iter("link")}
    assert links == {f"robot1/{n}" for n in ("base_link", "leg1_link", "leg1_end", "feet",
                                              "leg2_link", "leg2_end", IMU_LINK)}
    joints = {j.get("name"): (j.get("type"), j.find("parent").get("link"), j.find("child").get("link"))
              for j in root.iter("joint")}
    assert set(joints) == set(JOINT_NAMES) | {IMU_JOINT}
    # The IMU is fixed on the body (the frame of the imu topic's header).
    assert joints[IMU_JOINT] == ("fixed", "robot1/base_link", f"robot1/{IMU_LINK}")
    children = [child for _, _, child in joints.values()]
    assert len(children) == len(set(children)) == len(links) - 1  # one parent per link
    assert links - set(children) == {"robot1/base_link"}          # the root
    assert float(root.find("link/inertial/mass").get("value")) == default_params.m1



@pytest.mark.parametrize("foot_mass", [1.0, 0.25, 0.0])
def test_the_urdf_weighs_what_the_scenario_does(default_params, foot_mass):
    # every link with mass has an inertial: body m1 plus feet foot_mass (legs are massless)
    params = dataclasses.replace(default_params, foot_mass=foot_mass)
    root = ET.fromstring(urdf(robot_model(params)))
    masses = {link.get("name"): float(link.find("inertial/mass").get("value"))
              for link in root.iter("link") if link.find("inertial") is not None}
    assert sum(masses.values()) == pytest.approx(params.m1 + params.foot_mass, rel=1e-12)
    assert masses.get("feet", 0.0) == foot_mass
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is not None:   # a proper inertia: positive, and the triangle inequality
            i = inertial.find("inertia")
            ixx, iyy, izz = (float(i.get(k)) for k in ("ixx", "iyy", "izz"))
            assert min(ixx, iyy, izz) > 0 and ixx + iyy >= izz and iyy + izz >= ixx

def test_joints_are_zero_at_rest_and_close_the_loop_in_motion(default_params):
    model = robot_model(default_params)
    stepper = Stepper(default_params, period=0.001)
    assert joint_positions(model, stepper.state) == pytest.approx((0.0,) * 5, abs=1e-12)
    geo = model.geometry
    for _ in range(400):  # the default generator walks it: stick and slip
        state = stepper.step((0.0, 0.0))
        names = dict(zip(JOINT_NAMES, joint_positions(model, state)))
        tree = urdf_tree(urdf(model), names)
        base = (np.eye(3), np.array([state.x, 0.0, geo.h + state.y]))
        # Hinge A (end of leg 1) and B (end of leg 2) where the model has them; B also lies on
        # the feet, the cut of the loop; the feet stay level.
        _, a = in_odom(tree, base, "leg1_end")
        _, b = in_odom(tree, base, "leg2_end")
        feet_rotation, feet = in_odom(tree, base, "feet")
        assert a == pytest.approx([state.feet_x - geo.a0x, 0.0, state.feet_z], abs=TOLERANCE)
        assert b == pytest.approx([state.feet_x - geo.b0x, 0.0, state.feet_z], abs=TOLERANCE)
        assert feet + feet_rotation @ [geo.a0x - geo.b0x, 0.0, 0.0] == pytest.approx(b, abs=TOLERANCE)
        assert feet_rotation == pytest.approx(np.eye(3), abs=1e-12)
        assert names["leg1_spring"] == pytest.approx(state.leg_lengths[0] - geo.l10, abs=TOLERANCE)
        assert names["leg2_spring"] == pytest.approx(state.leg_lengths[1] - geo.l20, abs=TOLERANCE)


def test_sim_publishes_description_joint_states_and_the_tree(make_sim, probe, executor,
                                                            spin_until, wait_matched):
    sim = make_sim(namespace="/r1")
    for topic, msg_type in (("/tf", TFMessage), ("/r1/joint_states", JointState),
                            ("/r1/robot_markers", MarkerArray)):
        probe.listen(topic, msg_type)
    for sub in list(probe.subscriptions):
        assert wait_matched(executor, sub)
    sim.advance(0.5)
    # A late subscriber (a viewer started later) still gets the URDF: transient local.
    description = []
    probe.create_subscription(String, "/r1/robot_description", description.append,
                              QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    # joint_states also carries the exciter rotor's encoder, in messages of its own.
    def mechanism():
        return [m for m in probe.received["/r1/joint_states"] if "exciter_rotor" not in m.name]

    assert spin_until(executor, lambda: description and len(probe.received["/tf"]) == 50
                      and len(mechanism()) == 50
                      and len(probe.received["/r1/robot_markers"]) == 50)
    text = description[0].data
    assert 'link name="r1/base_link"' in text
    geo = sim.geometry
    for tf, joints, markers in zip(probe.received["/tf"], mechanism(),
                                   probe.received["/r1/robot_markers"]):
        assert list(joints.name) == list(JOINT_NAMES)
        assert convert.stamp_to_ns(joints.header.stamp) == convert.stamp_to_ns(tf.transforms[0].header.stamp)
        by_child = {t.child_frame_id: t for t in tf.transforms}
        assert {t.header.frame_id for t in tf.transforms} <= {"r1/odom", *by_child}
        odom_base = by_child["r1/base_link"]
        assert odom_base.header.frame_id == "r1/odom"
        base_position = odom_base.transform.translation
        base = (quaternion_matrix(odom_base.transform.rotation),
                np.array([base_position.x, base_position.y, base_position.z]))
        # What robot_state_publisher would make of robot_description + joint_states ...
        expected = urdf_tree(text, dict(zip(joints.name, joints.position)))
        # ... is what the sim put on /tf.
        published = {}
        for child, t in by_child.items():
            if child == "r1/base_link":
                continue
            tr = t.transform.translation
            published[child] = (t.header.frame_id, quaternion_matrix(t.transform.rotation),
                                np.array([tr.x, tr.y, tr.z]))
        assert set(published) == set(expected)
        for child, (parent, rotation, translation) in expected.items():
            assert published[child][0] == parent
            assert published[child][1] == pytest.approx(rotation, abs=1e-12)
            assert published[child][2] == pytest.approx(translation, abs=TOLERANCE)
        # The legs end at the hinges the markers draw (leg 1 A-D, leg 2 B-D).
        _, leg1, leg2, _, _ = markers.markers
        for marker, link in ((leg1, "r1/leg1_end"), (leg2, "r1/leg2_end")):
            _, hinge = in_odom(published, base, link)
            assert hinge == pytest.approx([marker.points[0].x, 0.0, marker.points[0].z], abs=TOLERANCE)
    assert sim.stepper.state.x != 0.0 and geo.h > 0.0


def test_frame_parameters_rename_and_unprefix_the_frames(make_sim, probe, executor, spin_until,
                                                        wait_matched):
    sim = make_sim(namespace="/r2", frame_prefix="", odom_frame_id="world", base_frame_id="body")
    assert sim.get_parameter("frame_prefix").value == ""
    probe.listen("/r2/odom", Odometry)
    probe.listen("/tf", TFMessage)
    for sub in list(probe.subscriptions):
        assert wait_matched(executor, sub)
    sim.advance(0.05)
    assert spin_until(executor, lambda: len(probe.received["/tf"]) == 5)
    odom = probe.received["/r2/odom"][-1]
    assert (odom.header.frame_id, odom.child_frame_id) == ("world", "body")
    tf = probe.received["/tf"][-1]
    assert (tf.transforms[0].header.frame_id, tf.transforms[0].child_frame_id) == ("world", "body")
    assert {t.header.frame_id for t in tf.transforms[1:]} == {"body", "leg1_link", "leg1_end",
                                                              "leg2_link"}
    assert ET.fromstring(sim.outputs.description.data).find("link").get("name") == "body"


def test_namespace_gives_the_default_prefix(make_sim):
    assert make_sim(namespace="/fleet/r3").get_parameter("frame_prefix").value == "fleet/r3/"
    assert make_sim().get_parameter("frame_prefix").value == ""


@pytest.mark.parametrize("settings, message", [
    ({"odom_frame_id": "/odom"}, "odom_frame_id"),
    ({"base_frame_id": ""}, "base_frame_id"),
    ({"frame_prefix": "robot 1/"}, "frame_prefix"),
    ({"odom_frame_id": "base_link"}, "both 'base_link'"),
])
def test_bad_frame_settings_are_refused(settings, message):
    with pytest.raises(ConfigError, match=message):
        SimSettings(**settings)
