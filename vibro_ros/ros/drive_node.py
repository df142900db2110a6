"""The ``drive`` example node: a periodic force on ``wrench`` (``ros2 run vibro_ros drive``).

Publishes ``F = amplitude*sin(omega*t + phase) + offset`` per axis at ``rate`` Hz, where t is
the node's time since its first tick: ``x`` forward (ROS x) and ``y`` up (ROS z; the same axis
names as the sim's ``excitation.x.*`` and ``excitation.y.*``). It logs what it publishes at the
start, every accepted parameter change and a summary at the end. It is the
README's example of another node driving the sim: run the sim with its built-in generator
off (``-p excitation.x.amplitude:=0.0 -p excitation.y.amplitude:=0.0``) and this node with
``-p use_sim_time:=true`` so that its timer and its t follow the sim's /clock. The defaults
reproduce the built-in generator of the default scenario (100 N at 30 rad/s on both axes).
"""

from __future__ import annotations

import math
import sys

from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.config import SimSettings
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import EXCITATION_RANGES, EXCITATION_UNITS
from vibro_ros.process import log_summary, parse_arguments, run_process
from vibro_ros.ros import convert
from vibro_ros.ros.parameters import declare_typed, integers_as_floats

DRIVE_DEFAULTS = {
    "x.amplitude": 100.0, "x.omega": 30.0, "x.phase": 0.0, "x.offset": 0.0,
    "y.amplitude": 100.0, "y.omega": 30.0, "y.phase": 0.0, "y.offset": 0.0,
}


class Drive(Node):
    """Publishes the periodic wrench; the force parameters can change at run time."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__("drive", **node_kwargs)
        for name, default in DRIVE_DEFAULTS.items():
            axis, _, field = name.partition(".")
            label = "forward (ROS x)" if axis == "x" else "up (ROS z, the sim's excitation.y)"
            unit = EXCITATION_UNITS[field]
            desc = ParameterDescriptor(description=f"{label} force {field} [{unit}]")
            if field in EXCITATION_RANGES:   # the sim's generator's ranges (finite)
                lower, upper = EXCITATION_RANGES[field]
                desc.floating_point_range = [FloatingPointRange(from_value=lower, to_value=upper)]
            declare_typed(self, name, default, desc)
        declare_typed(self, "rate", 100.0, ParameterDescriptor(
            description="publishing rate [Hz] (node clock: sim time with use_sim_time)",
            read_only=True,
            floating_point_range=[FloatingPointRange(from_value=1.0, to_value=10000.0)]))
        declare_typed(self, "max_force", SimSettings.max_force, ParameterDescriptor(
            description="largest planar force to publish [N] (the sim's max_force)",
            read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e9)]))
        self.add_pre_set_parameters_callback(integers_as_floats(self))
        self.add_on_set_parameters_callback(self.parameters_callback)
        self._values = {name: self.get_parameter(name).value for name in DRIVE_DEFAULTS}
        reason = self.check(self._values)   # the start-up values as any later set
        if reason:
            raise ConfigError(f"drive parameters: {reason}")
        self._msg = WrenchStamped()
        self._start_ns: int | None = None
        self.published = 0
        self._pub = self.create_publisher(WrenchStamped, "wrench", QoSProfile(depth=10))
        self.create_timer(1.0 / self.get_parameter("rate").value, self.timer_callback)
        self.add_post_set_parameters_callback(self.parameters_applied_callback)
        self.get_logger().info(f"publishing on {self._pub.topic_name} at "
                               f"{self.get_parameter('rate').value:g} Hz: {self.describe()}")

    def describe(self) -> str:
        """The forces being published, as one line."""
        v = self._values
        return ", ".join(f"F{a} = {v[a + '.amplitude']:g}*sin({v[a + '.omega']:g}*t + "
                         f"{v[a + '.phase']:g}) + {v[a + '.offset']:g} N" for a in ("x", "y"))

    def force(self, t: float) -> tuple[float, float]:
        """(forward, up) force [N] at time ``t`` [s] since the first tick."""
        v = self._values
        return tuple(v[f"{a}.amplitude"] * math.sin(v[f"{a}.omega"] * t + v[f"{a}.phase"])
                     + v[f"{a}.offset"] for a in ("x", "y"))

    def timer_callback(self) -> None:
        now = self.get_clock().now().nanoseconds
        if self._start_ns is None:
            self._start_ns = now
        force = self.force((now - self._start_ns) * 1e-9)
        self._pub.publish(convert.force_to_wrench(force, now, self._msg))
        self.published += 1

    def parameters_callback(self, changes: list[Parameter]) -> SetParametersResult:
        updated = dict(self._values)
        updated.update({p.name: p.value for p in changes if p.name in updated})
        reason = self.check(updated)
        # Validation only: rclpy may still refuse the set after this callback (another
        # callback, a descriptor), so the new forces are taken in the post-set callback.
        return SetParametersResult(successful=not reason, reason=reason)

    def check(self, values: dict) -> str:
        """Why the forces ``values`` cannot be published ('' = they can), as the sim would
        judge the wrenches: every value a finite number, and the largest planar force,
        hypot(|x.amplitude| + |x.offset|, |y.amplitude| + |y.offset|), at most ``max_force``
        [N] (the sim's default: it refuses every wrench above its own)."""
        bad = [f"{k} = {v!r}" for k, v in values.items()
               if not isinstance(v, float) or not math.isfinite(v)]
        if bad:
            return f"must be finite numbers: {', '.join(bad)}"
        peak = math.hypot(*(abs(values[f"{a}.amplitude"]) + abs(values[f"{a}.offset"])
                            for a in ("x", "y")))
        limit = self.get_parameter("max_force").value
        if peak > limit:
            return (f"the peak force hypot(|x.amplitude| + |x.offset|, |y.amplitude| + "
                    f"|y.offset|) = {peak:.6g} N exceeds max_force {limit:g} N (the sim refuses "
                    "every wrench above its max_force)")
        return ""

    def parameters_applied_callback(self, changes: list[Parameter]) -> None:
        """Take an accepted set: the forces published from the next tick on."""
        ours = {p.name: p.value for p in changes if p.name in self._values}
        if ours:
            self._values = {**self._values, **ours}
            self.get_logger().info(f"now publishing {self.describe()}")

    def summary(self) -> str:
        """What the node did: messages published and over how long (node time)."""
        if self._start_ns is None:
            return "published nothing"
        seconds = (self.get_clock().now().nanoseconds - self._start_ns) * 1e-9
        return f"published {self.published} wrench commands over {seconds:.2f} s"


def main(argv: list[str] | None = None) -> int:
    """``drive [--duration SEC] [--ros-args ...]``: publish until Ctrl-C/SIGTERM or --duration
    (exit status 0); 2 for bad arguments."""
    argv = list(sys.argv if argv is None else argv)
    parser = ToolParser(
        prog=program_name("drive"),
        description="Publish a periodic wrench command F = amplitude*sin(omega*t + phase) + offset "
                    "per axis (x forward, y up = ROS z, as the sim's excitation) on 'wrench'.",
        epilog="Parameters: " + ", ".join(f"{k} (default {v:g})" for k, v in DRIVE_DEFAULTS.items())
               + f", rate (default 100 Hz), max_force (default {SimSettings.max_force:g} N). Example: drive --ros-args -p use_sim_time:=true "
               "-p x.amplitude:=80.0")
    parser.add_argument("--duration", type=float, default=None, metavar="SEC",
                        help="stop after this many seconds of node time (default: until Ctrl-C; inf: "
                             "the same)")
    args = parse_arguments(parser, argv)   # exits 2 on bad ROS arguments

    def until(nodes):
        node = nodes[0]
        if args.duration is None:
            return None
        end = node.get_clock().now().nanoseconds + round(args.duration * 1e9)
        return lambda: node.get_clock().now().nanoseconds >= end
    return run_process("drive", argv, lambda process: Drive(), until=until, finish=log_summary)

if __name__ == "__main__":
    sys.exit(main())
