"""Exact CDR (vibro_ros.messages.cdr): the generated encoders against rclpy and the bag readers
(rosbags, mcap_ros2) the recordings are read with."""

from __future__ import annotations

import importlib
import random
import types

import pytest
from bagcheck import fill, plain
from mcap_ros2._dynamic import generate_dynamic
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from vibro_ros.exceptions import RecordingError
from vibro_ros.messages.cdr import CdrEncoders
from vibro_ros.messages.schema import MessageDefinitions
from vibro_ros.recording.derive import stamp_reader, tf_from_odometry

TYPES = ["nav_msgs/msg/Odometry", "geometry_msgs/msg/WrenchStamped", "sensor_msgs/msg/JointState",
         "std_msgs/msg/UInt8", "visualization_msgs/msg/MarkerArray", "diagnostic_msgs/msg/DiagnosticArray",
         "rosgraph_msgs/msg/Clock", "std_msgs/msg/Empty", "sensor_msgs/msg/Image", "sensor_msgs/msg/BatteryState",
         "sensor_msgs/msg/NavSatFix", "std_msgs/msg/Float64MultiArray", "sensor_msgs/msg/PointCloud2",
         "std_msgs/msg/ByteMultiArray", "sensor_msgs/msg/CameraInfo", "nav_msgs/msg/OccupancyGrid",
         "trajectory_msgs/msg/JointTrajectory", "std_msgs/msg/Bool", "std_msgs/msg/Char",
         "shape_msgs/msg/Mesh", "sensor_msgs/msg/LaserScan", "visualization_msgs/msg/InteractiveMarker"]
STORE = get_typestore(Stores.ROS2_JAZZY)
ENCODERS = CdrEncoders()


def message_class(type_name):
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


@pytest.mark.parametrize("type_name", TYPES)
def test_encoding_is_exact_cdr(type_name):
    cls = message_class(type_name)
    rng = random.Random(type_name)
    decode = generate_dynamic(type_name, MessageDefinitions().schema_text(type_name))[type_name]
    for trial in range(25):
        msg = cls() if trial == 0 else fill(cls(), rng)
        ours = ENCODERS.encode(msg)
        assert ENCODERS.encoder(type_name, rclpy=True)(msg) == ours
        # rclpy decodes it to the same message
        assert plain(deserialize_message(ours, cls)) == plain(msg)
        # rosbags (strict about the length) decodes it and re-encodes the same bytes
        assert STORE.serialize_cdr(STORE.deserialize_cdr(ours, type_name), type_name) == ours
        # rclpy's own bytes agree up to padding and its possible trailing bytes
        theirs = serialize_message(msg)
        assert len(theirs) >= len(ours)
        assert plain(STORE.deserialize_cdr(theirs[:len(ours)], type_name)) == \
            plain(STORE.deserialize_cdr(ours, type_name))
        # mcap_ros2 decodes it from the schema text (it reads 'char' as a signed octet)
        decoded = plain(decode(ours))
        if type_name == "std_msgs/msg/Char":
            decoded["data"] %= 256
        assert decoded == plain(msg)


def test_the_recorders_bytes_are_exact_cdr_that_rosbags_reads():
    """What the recorder stores: exact CDR, no trailing bytes, read back by rosbags."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import UInt8
    assert ENCODERS.encode(UInt8(data=7)) == b"\x00\x01\x00\x00\x07"
    joints = JointState(name=["a"], position=[1.0])
    ours = ENCODERS.encode(joints)
    assert plain(STORE.deserialize_cdr(ours, "sensor_msgs/msg/JointState")) == plain(joints)


@pytest.mark.xfail(strict=True, reason="canary: rclpy's serialize_message (Jazzy) returns "
                   "trailing bytes beyond the CDR data, which rosbags rejects ('size "
                   "mismatch'); the recorder encodes itself for that reason. When this passes "
                   "(rclpy fixed), the recorder may store serialize_message output instead.")
def test_canary_rclpy_serializes_exact_cdr():
    from sensor_msgs.msg import JointState
    from std_msgs.msg import UInt8
    for msg in (UInt8(data=7), JointState(name=["a"], position=[1.0])):
        assert serialize_message(msg) == ENCODERS.encode(msg)


def test_plain_objects_encode_like_rclpy_messages():
    from geometry_msgs.msg import TransformStamped
    msg = fill(TransformStamped(), random.Random(3))
    t = msg.transform
    ns = types.SimpleNamespace(
        header=types.SimpleNamespace(stamp=msg.header.stamp, frame_id=msg.header.frame_id),
        child_frame_id=msg.child_frame_id,
        transform=types.SimpleNamespace(translation=t.translation, rotation=t.rotation))
    assert ENCODERS.encode(ns, "geometry_msgs/msg/TransformStamped") == ENCODERS.encode(msg)


def test_tf_message_without_tf2_msgs():
    from geometry_msgs.msg import TransformStamped
    transforms = [fill(TransformStamped(), random.Random(i)) for i in range(2)]
    data = ENCODERS.encode(types.SimpleNamespace(transforms=transforms), "tf2_msgs/msg/TFMessage")
    decoded = STORE.deserialize_cdr(data, "tf2_msgs/msg/TFMessage")
    assert [plain(t) for t in decoded.transforms] == [plain(t) for t in transforms]


def test_tf_from_odometry_copies_header_frames_and_pose():
    from nav_msgs.msg import Odometry
    rng = random.Random(5)
    for frame, child in [("odom", "base_link"), ("o", "b"), ("", ""), ("robot1/odom", "robot1/base_link")]:
        odom = fill(Odometry(), rng)
        odom.header.frame_id, odom.child_frame_id = frame, child
        tf = STORE.deserialize_cdr(tf_from_odometry(ENCODERS.encode(odom)), "tf2_msgs/msg/TFMessage")
        (t,) = tf.transforms
        assert plain(t.header) == plain(odom.header) and t.child_frame_id == child
        pose = odom.pose.pose
        assert plain(t.transform.translation) == plain(pose.position)
        assert plain(t.transform.rotation) == plain(pose.orientation)
    with pytest.raises(RecordingError):
        tf_from_odometry(b"\x00\x01\x00\x00\x00")


def test_stamp_reader_reads_header_and_clock_stamps():
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import UInt8
    defs = MessageDefinitions()
    odom = Odometry()
    odom.header.stamp.sec, odom.header.stamp.nanosec = 12, 345
    assert stamp_reader(defs, Odometry)(ENCODERS.encode(odom)) == 12_000_000_345
    clock = Clock()
    clock.clock.sec = 3
    assert stamp_reader(defs, Clock)(ENCODERS.encode(clock)) == 3_000_000_000
    assert stamp_reader(defs, UInt8) is None
    empty_tf = ENCODERS.encode(types.SimpleNamespace(transforms=[]), "tf2_msgs/msg/TFMessage")
    assert stamp_reader(defs, "tf2_msgs/msg/TFMessage")(empty_tf) is None


def test_bad_values_name_the_type():
    from geometry_msgs.msg import PoseWithCovariance
    from nav_msgs.msg import Odometry
    with pytest.raises(RecordingError, match="nav_msgs/msg/Odometry"):
        ENCODERS.encode(types.SimpleNamespace(header=None), "nav_msgs/msg/Odometry")
    bad = types.SimpleNamespace(pose=PoseWithCovariance().pose, covariance=[0.0] * 35)
    with pytest.raises(RecordingError, match="36"):
        ENCODERS.encode(bad, "geometry_msgs/msg/PoseWithCovariance")
    with pytest.raises(RecordingError, match="Odometry"):
        ENCODERS.encoder(Odometry, rclpy=True)(PoseWithCovariance())
    from vibro_ros.messages.schema import EmbeddedType
    defs = MessageDefinitions(embedded={"test_msgs/msg/W": EmbeddedType("wstring w\n", "")})
    with pytest.raises(RecordingError, match="wstring.*test_msgs/msg/W.w"):
        CdrEncoders(defs).encoder("test_msgs/msg/W")
