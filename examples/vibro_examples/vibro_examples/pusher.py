"""``pusher``: a bang-bang speed controller for the vibro_ros robot.

On every odom message it pushes the body forward with ``force`` newtons while the measured
forward speed is below ``target_speed``, and lets go (0 N) once it is at or above it. The
command goes out on ``wrench`` (geometry_msgs/WrenchStamped, ``force.x`` forward), stamped
with the odom message's time, so the node works on sim time without a timer of its own.

Run it against the sim with the built-in generator off::

    ros2 run vibro_ros sim --ros-args -p excitation.x.amplitude:=0.0 -p excitation.y.amplitude:=0.0
    ros2 run vibro_examples pusher --ros-args -p use_sim_time:=true -p target_speed:=0.3
"""

from __future__ import annotations

import sys

import rclpy
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

QOS = QoSProfile(depth=10)


class Pusher(Node):
    """Bang-bang on the forward speed: ``force`` [N] below ``target_speed`` [m/s], else 0."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__("pusher", **node_kwargs)
        self.declare_parameter("target_speed", 0.2, ParameterDescriptor(
            description="forward speed to hold [m/s]",
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=10.0)]))
        self.declare_parameter("force", 300.0, ParameterDescriptor(
            description="forward push while too slow [N]",
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1000.0)]))
        self.pushes = 0          # odom messages answered with a push
        self.releases = 0        # odom messages answered with 0 N
        self._msg = WrenchStamped()
        self._pub = self.create_publisher(WrenchStamped, "wrench", QOS)
        self.create_subscription(Odometry, "odom", self.odom_callback, QOS)

    def command(self, speed: float) -> float:
        """Forward force [N] for a measured forward ``speed`` [m/s]."""
        if speed < self.get_parameter("target_speed").value:
            return self.get_parameter("force").value
        return 0.0

    def odom_callback(self, msg: Odometry) -> None:
        force = self.command(msg.twist.twist.linear.x)
        if force > 0.0:
            self.pushes += 1
        else:
            self.releases += 1
        self._msg.header.stamp = msg.header.stamp
        self._msg.header.frame_id = msg.child_frame_id
        self._msg.wrench.force.x = force
        self._pub.publish(self._msg)


def main(args: list[str] | None = None) -> int:
    """``pusher [--ros-args ...]``: run until Ctrl-C."""
    try:
        with rclpy.init(args=args):
            node = Pusher()
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
