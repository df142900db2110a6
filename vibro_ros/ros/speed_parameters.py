"""The parameters of the ``speed_controller`` node (vibro_ros.ros.speed_controller): names,
defaults, descriptions with units, and the ranges rclpy checks on a run-time set. See
docs/speed_control.md."""

from __future__ import annotations

import math

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.node import Node

from vibro_ros.control.loop import KI, KP, ROTOR_KI, ROTOR_KP
from vibro_ros.ros.parameters import declare_typed, integers_as_floats

LEASE_SETTING = "excitation_lease"   # the sim's (vibro_ros.ros.lease)
DEFAULT_LEASE = 2.0                  # [s] sim time
# [Hz] rotor speed commands: every 0.05 s, a tenth of the sim's default command_timeout
ROTOR_COMMAND_RATE = 20.0

GAINS = {   # SpeedLoop's keyword arguments: (default, description)
    "kp": (KP, "proportional gain of the speed loop [-]"),
    "ki": (KI, "integral gain of the speed loop [1/s]"),
}
ROTOR_GAINS = {   # the same with the unbalanced exciter (a rotor map): name -> SpeedLoop's
    "rotor_kp": ("kp", ROTOR_KP, "proportional gain of the rotor loop, on the relative force "
                                 "error [-] (unbalanced exciter)"),
    "rotor_ki": ("ki", ROTOR_KI, "integral gain of the rotor loop [1/s] (unbalanced exciter)"),
}


def _described(description: str, *, read_only: bool = True, low: float | None = None,
               high: float = math.inf) -> ParameterDescriptor:
    desc = ParameterDescriptor(description=description, read_only=read_only)
    if low is not None:
        desc.floating_point_range = [FloatingPointRange(from_value=low, to_value=high)]
    return desc


def declare_parameters(node: Node) -> None:
    """Declare every parameter of the controller on ``node``, with its descriptor (an integer
    for a float parameter, ``-p rotor_command_rate:=20`` or a run-time set, is taken as that
    float)."""
    declare_typed(node, "sim", "vibro_sim", _described(
        "name of the sim node to drive, relative to this node's namespace"))
    declare_typed(node, "scenario", "", _described(
        "scenario file (params-file YAML) the speed map is computed for; '' = the default"))
    declare_typed(node, "speed_map", "", _described(
        "speed map CSV written by vibro-sweep; '' = compute it at start"))
    declare_typed(node, "command_timeout", 0.5, _described(
        "stop the excitation this long after the last accepted cmd_vel [s, node clock]",
        read_only=False, low=1e-3))
    declare_typed(node, LEASE_SETTING, DEFAULT_LEASE, _described(
        "the sim's excitation lease this node holds and renews every quarter of it: "
        "killed, the sim turns its generator off this long after the last renewal [s, "
        "sim time]; 0 = none", low=0.0, high=86400.0))
    declare_typed(node, "position_source", "odom", _described(
        "what the loop measures the position with: 'odom' (the sim's ground truth) or "
        "'tracked_pose' (the lab's motion capture, noise and latency: what hardware has)"))
    declare_typed(node, "rotor_command_rate", ROTOR_COMMAND_RATE, _described(
        "rate of the rotor speed commands on 'commands' (unbalanced exciter) [Hz, node "
        "clock]; well inside the sim's command_timeout", low=0.1, high=1000.0))
    declare_typed(node, "diagnostics_rate", 1.0, _described(
        "diagnostics rate [Hz, wall time]", low=1e-3, high=1000.0))
    for name, (default, text) in GAINS.items():
        declare_typed(node, name, default, _described(text, low=0.0))
    for name, (_, default, text) in ROTOR_GAINS.items():
        declare_typed(node, name, default, _described(text, low=0.0))
    declare_typed(node, "rotor_twin", True, _described(
        "unbalanced exciter: at a step down to a slower target, fit the twin (friction "
        "scale, incline) to the run since the last rest, brake, then hold its rotor speed"))
    node.add_pre_set_parameters_callback(integers_as_floats(node))   # ros2 param set ... 1
