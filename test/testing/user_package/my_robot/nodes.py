"""Two nodes as a user would write them: relative topic names, no vibro_ros import."""

from __future__ import annotations

from geometry_msgs.msg import Twist, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile

PUSH = 200.0   # [N] above static friction of the default robot (mu_s * m1 * g = 176.6 N)


class Pusher(Node):
    """Pushes the body forward on every odom while it is slower than 0.1 m/s."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__("pusher", **node_kwargs)
        self.pub = self.create_publisher(WrenchStamped, "wrench", QoSProfile(depth=10))
        self.create_subscription(Odometry, "odom", self.on_odom, QoSProfile(depth=10))

    def on_odom(self, msg: Odometry) -> None:
        out = WrenchStamped()
        out.header.stamp = msg.header.stamp
        out.wrench.force.x = PUSH if msg.twist.twist.linear.x < 0.1 else 0.0
        self.pub.publish(out)


class Cruise(Node):
    """Asks for ``speed`` [m/s] on cmd_vel every 0.1 s of its clock, as a planner would."""

    def __init__(self, speed: float, **node_kwargs) -> None:
        super().__init__("cruise", **node_kwargs)
        self.pub = self.create_publisher(Twist, "cmd_vel", QoSProfile(depth=10))
        self.msg = Twist()
        self.msg.linear.x = float(speed)
        self.create_timer(0.1, lambda: self.pub.publish(self.msg))
