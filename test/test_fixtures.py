"""The shared fixtures themselves: isolation settings and a pub/sub round trip."""

import os
import subprocess
import sys

from std_msgs.msg import UInt8

from vibro_ros.testing.isolation import DOMAIN_IDS


def test_environment_is_isolated(ros_context, ros_env):
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    domain_id = ros_context.get_domain_id()
    assert domain_id in DOMAIN_IDS
    assert os.environ["ROS_DOMAIN_ID"] == str(domain_id)
    assert sys.prefix in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep)
    out = subprocess.run([sys.executable, "-c", "import os; print(os.environ['ROS_DOMAIN_ID'])"],
                         env=ros_env, capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == str(domain_id)


def test_pub_sub_round_trip(ros_context, executor, spin_until, wait_matched):
    from rclpy.node import Node

    node = Node("fixture_probe", context=ros_context)
    executor.add_node(node)
    got = []
    sub = node.create_subscription(UInt8, "probe", got.append, 10)
    pub = node.create_publisher(UInt8, "probe", 10)
    try:
        assert wait_matched(executor, pub) and wait_matched(executor, sub)
        pub.publish(UInt8(data=3))
        assert spin_until(executor, lambda: got)
        assert got[0].data == 3
    finally:
        executor.remove_node(node)
        node.destroy_node()
