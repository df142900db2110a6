"""The speed controller's output to an unbalanced exciter: rotor speed commands on ``commands``.

With ``excitation.model: unbalanced`` the sim takes no generator parameters that matter; its
only actuator is the rotor speed, commanded as ros2_control's forward_command_controller
takes a velocity command (std_msgs/Float64MultiArray, one element for all rotors [rad/s]; see
vibro_ros.ros.rotor_input). The sim's watchdog stops the rotors ``command_timeout`` of sim
time after the last command, so the controller re-sends the wanted speed at a steady rate
(``rotor_command_rate`` on the node clock, sim time under use_sim_time), well inside that
timeout, and at once on every change. The stream is also the controller's lease: killed,
the controller stops sending and the sim stops the rotors one command_timeout later (no
``excitation_lease`` parameter is set).
"""

from __future__ import annotations

from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from vibro_ros.control import Gait
from vibro_ros.ros.outputs import QOS

COMMANDS_TOPIC = "commands"     # relative: the robot's namespace, as the sim's subscription


class RotorOutput:
    """Publishes the wanted rotor gait's speed on ``commands`` of ``node`` at ``rate`` [Hz,
    node clock] and on every change (:meth:`send`)."""

    def __init__(self, node: Node, rate: float) -> None:
        self.node = node
        self.publisher = node.create_publisher(Float64MultiArray, COMMANDS_TOPIC, QOS)
        self.topic = self.publisher.topic_name
        self.wanted: Gait | None = None
        self.sent = 0                       # commands published
        self.last_speed: float | None = None
        self._msg = Float64MultiArray(data=[0.0])
        node.create_timer(1.0 / rate, self._tick)

    @property
    def matched(self) -> bool:
        """Whether a subscriber (the sim) takes the commands."""
        return self.publisher.get_subscription_count() > 0

    def send(self, gait: Gait) -> None:
        """Command ``gait``'s rotor speed (0 for a stop gait) now and from now on."""
        self.wanted = gait
        self._tick()

    def _tick(self) -> None:
        if self.wanted is None:
            return
        speed = 0.0 if self.wanted.is_stop else float(self.wanted.omega)
        self._msg.data = [speed]
        self.publisher.publish(self._msg)
        self.sent += 1
        self.last_speed = speed


__all__ = ["COMMANDS_TOPIC", "RotorOutput"]
