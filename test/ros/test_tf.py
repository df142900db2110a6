"""/tf in every install: the sim publishes tf2_msgs/TFMessage, also where tf2_msgs came from
the set-up's own build (interfaces/tf2_msgs), and another process receives it over DDS as the
type ROS 2 Jazzy defines (same type hash)."""

from __future__ import annotations

import os
import signal

from nav_msgs.msg import Odometry
from simcheck import finish
from tf2_msgs.msg import TFMessage

from vibro_ros.ros import convert

START_TIMEOUT = 30.0  # [s] wall: interpreter start, imports and DDS discovery on a busy box
# RIHS01 type hash of tf2_msgs/msg/TFMessage in ROS 2 Jazzy (what /opt/ros/jazzy's
# tf2_msgs announces): a build whose definition differs would not match Jazzy's nodes.
# A namespace of this run's own: another run on the same ROS domain may publish /tf too.
NS = f"tf{os.getpid()}"
JAZZY_TF_MESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


def test_sim_process_publishes_tf_with_the_jazzy_type_hash(executor, probe, spin_until,
                                                          sim_process):
    proc = sim_process("--real-time-factor", "0", "--ros-args", "-r", f"__ns:=/{NS}")
    probe.listen("/tf", TFMessage)
    probe.listen(f"/{NS}/odom", Odometry)
    assert spin_until(executor, lambda: len(probe.received["/tf"]) > 20
                      and probe.received[f"/{NS}/odom"], timeout=START_TIMEOUT), \
        "no /tf from the sim process"
    # The endpoint's node namespace comes with the participant's graph info, which DDS may
    # deliver after the first samples: wait for it rather than read it once.
    def ours_on_tf():
        return [i for i in probe.get_publishers_info_by_topic("/tf") if i.node_namespace == f"/{NS}"]
    assert spin_until(executor, lambda: len(ours_on_tf()) == 1, timeout=START_TIMEOUT), \
        f"/tf publishers: {probe.get_publishers_info_by_topic('/tf')}"
    (info,) = ours_on_tf()
    assert info.topic_type == "tf2_msgs/msg/TFMessage"
    assert str(info.topic_type_hash) == JAZZY_TF_MESSAGE_HASH
    rc, out = finish(proc, signal.SIGINT)
    assert rc == 0, out
    # odom -> base_link agrees with the odometry of the same instant.
    odom = {convert.stamp_to_ns(m.header.stamp): m for m in probe.received[f"/{NS}/odom"]}
    matched = 0
    ours = [m for m in probe.received["/tf"] if m.transforms[0].header.frame_id == f"{NS}/odom"]
    assert len(ours) > 20
    for msg in ours:
        base = next(t for t in msg.transforms if t.child_frame_id == f"{NS}/base_link")
        pose = odom.get(convert.stamp_to_ns(base.header.stamp))
        if pose is not None:
            matched += 1
            assert base.transform.translation.x == pose.pose.pose.position.x
            assert base.transform.translation.z == pose.pose.pose.position.z
    assert matched > 10
