"""The ROS 2 side of vibro_ros: thin rclpy nodes over the model (docs/ros_interface.md).

The sim node ``vibro_sim`` (sim_node, with its parameters, pacing, stepping, outputs,
services and reports in their own modules), the example driver (drive_node), several robots
on one clock (fleet), the cmd_vel speed controller (speed_controller), the URDF and TF
(robot_model) and the live Foxglove view (live_view). Nothing under vibro_ros.model imports
from here.
"""
