"""The unbalanced exciter's rotor speed commands over ROS.

ros2_control's convention for a velocity command (forward_command_controller): a
std_msgs/Float64MultiArray on ``commands``, one element per rotor [rad/s] (a single element
drives every rotor). The raw bytes go through the one safe decoder (:mod:`inbound`); a command
is refused, counted by kind and logged (throttled) as a wrench command is: not decodable,
too long, a count that fits no rotor layout, a non-finite element or one past the exciter's
``max_speed``. An accepted command holds until ``command_timeout`` of sim time passes without
a new one; then the watchdog stops the rotors (command 0), as it drops a wrench.
"""

from __future__ import annotations

import math

from std_msgs.msg import Float64MultiArray

from vibro_ros.model.params import Params
from vibro_ros.ros import inbound
from vibro_ros.ros.convert import (REJECT_COUNT, REJECT_MALFORMED, REJECT_NO_ROTORS,
                                   REJECT_NON_FINITE, REJECT_TOO_LARGE)
from vibro_ros.ros.outputs import QOS

COMMANDS_TOPIC = "commands"
MAX_ROTOR_COMMAND_BYTES = 256   # two doubles and the layout take ~60 bytes


def rotor_speeds(msg: Float64MultiArray, params: Params) -> tuple[tuple[float, ...] | None, str]:
    """The command's speeds [rad/s], one per rotor, or ``(None, reason)`` (reason starting with
    its kind and a colon) for a command the exciter of ``params`` refuses."""
    ex = params.excitation
    if ex.model != "unbalanced":
        return None, (f"{REJECT_NO_ROTORS}: excitation.model is {ex.model!r}; rotor speed "
                      "commands need 'unbalanced'")
    u = ex.unbalanced
    values = list(msg.data)
    if len(values) not in (1, u.rotors):
        return None, (f"{REJECT_COUNT}: {len(values)} elements for {u.rotors} rotor(s) "
                      f"(give 1 for all or {u.rotors})")
    bad = [f"[{i}] = {v}" for i, v in enumerate(values) if not math.isfinite(v)]
    if bad:
        return None, f"{REJECT_NON_FINITE}: {', '.join(bad)}"
    over = [f"[{i}] = {v!r}" for i, v in enumerate(values) if abs(v) > u.max_speed]
    if over:
        return None, (f"{REJECT_TOO_LARGE}: rotor speed {', '.join(over)} rad/s exceeds "
                      f"max_speed {u.max_speed!r} rad/s")
    return tuple(values) * (u.rotors if len(values) == 1 else 1), ""


class RotorCommands:
    """The ``commands`` subscription of ``node`` (the sim): decode, validate, hold in the
    node's stepping loop (its watchdog), count refusals in the node's stats."""

    def __init__(self, node) -> None:
        self.node = node
        node.create_subscription(Float64MultiArray, COMMANDS_TOPIC, self.callback, QOS, raw=True)

    def callback(self, data: bytes) -> None:
        node = self.node
        node.stats.commands += 1
        msg, reason = inbound.decode(data, Float64MultiArray, MAX_ROTOR_COMMAND_BYTES,
                                     "a rotor speed command")
        speeds = None
        if msg is not None:
            node.outputs.record(COMMANDS_TOPIC, msg, node.sim_time_ns)
            speeds, reason = rotor_speeds(msg, node.stepper.params)
        if speeds is None:
            kind = reason.partition(":")[0] or REJECT_MALFORMED
            total = node.stats.reject(kind)
            if node._throttle.ready("rejected rotor"):
                node.get_logger().warning(f"rejected rotor speed command ({total} rejected so "
                                          f"far): {reason}")
            return
        node.loop.hold_rotors(speeds, node.settings.command_timeout)


__all__ = ["COMMANDS_TOPIC", "RotorCommands", "rotor_speeds"]
