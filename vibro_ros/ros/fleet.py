"""Several robots in one process on one clock: ``ros2 run vibro_ros fleet --robots 3``.

Separately started sims each count their own sim time from their own start, so their stamps
disagree with each other and with the one /clock. The fleet instead builds one
:class:`~vibro_ros.ros.sim_node.VibroSim` per robot (namespaces ``/robot1`` ... ``/robotN``,
frames ``robot1/odom`` ...), paces them all with one :class:`Pacer` on one step count and
publishes /clock itself (the node ``/vibro_fleet``), so every robot's stamps are the same sim
time as /clock, whichever robots come and go. Each robot keeps its own topics, parameters and
services: ``~/reset`` resets that robot, and ``~/pause`` freezes that robot while the fleet's
time runs on (it keeps publishing its frozen state with the current stamps). The robots share
the physics and publish rates and the fleet's real-time factor (``--real-time-factor`` or
robot 1's ``real_time_factor`` at start).

The fleet node serves the standard simulation_interfaces services for the whole world
(vibro_ros.ros.fleet_world): its state (a paused fleet stops its time), stepping, resets, the
robots as entities, and spawning robots from scenario files into the running world and
deleting them. A fleet holds at most MAX_ROBOTS robots.
"""

from __future__ import annotations

import math
import re
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.exceptions import ConfigError
from vibro_ros.process import parse_arguments, run_process
from vibro_ros.ros import convert
from vibro_ros.ros.outputs import QOS
from vibro_ros.ros.pacing import MAX_CATCH_UP, Pacer, tick_period
from vibro_ros.ros.sim_control import PAUSED_CLOCK_PERIOD
from vibro_ros.ros.sim_node import LOG_THROTTLE, LONGEST_TICK, SHORTEST_TICK, TICK_BUDGET, VibroSim
from vibro_ros.ros.stepping import CHUNK_STEPS, publish_step, stamp_ns
from vibro_ros.ros.world import entity_name

FLEET_NODE = "vibro_fleet"
# Most robots in one fleet (at start and spawned): each is a node with its own topics and
# services (a few MB); one core steps some tens of them in real time (bench/bench_fleet.py).
MAX_ROBOTS = 100


class Stopped(Exception):
    """A stop signal arrived while the fleet was being built."""


class Fleet(Node):
    """Paces ``robots`` (VibroSim nodes made with ``run_timer=False`` and ``in_fleet=True``) on
    one step count and publishes /clock (unless ``publish_clock`` is false).

    With ``run_timer=False`` nothing steps by itself: call :meth:`advance_to` (tests)."""

    def __init__(self, robots: list[VibroSim], *, run_timer: bool = True,
                 publish_clock: bool = True, **node_kwargs) -> None:
        super().__init__(FLEET_NODE, **node_kwargs)
        if not robots:
            raise ConfigError("a fleet needs at least one robot")
        first = robots[0].settings
        for robot in robots[1:]:
            s = robot.settings
            if (s.physics_rate, s.publish_rate) != (first.physics_rate, first.publish_rate):
                raise ConfigError(
                    f"{robot.get_namespace()}: physics_rate {s.physics_rate:g} Hz and publish_rate "
                    f"{s.publish_rate:g} Hz must be robot 1's ({first.physics_rate:g}, "
                    f"{first.publish_rate:g} Hz): the fleet steps them together")
        self.robots: list[VibroSim] = []
        self.entities: dict[str, VibroSim] = {}     # entity name -> robot
        self.spawned: dict[str, str] = {}           # entity name -> scenario file (spawned ones)
        for robot in robots:
            self.add(entity_name(robot.get_namespace()), robot)
        self.steps = 0                       # the fleet's sim time [physics steps]
        self.rate = first.physics_rate
        self.publish_rate = first.publish_rate
        self.real_time_factor = first.real_time_factor
        self.status_period = first.status_period
        self.paused = False                  # the fleet's time stands still
        self.stop_step: int | None = None    # stepping ends here (--duration)
        self._ns_per_step = 1e9 / self.rate
        self._publish_index = 1
        self._next_publish = publish_step(1, self.rate, self.publish_rate)
        self._clock_msg = ClockMsg()
        self._clock_pub = (self.create_publisher(ClockMsg, "/clock", QOS)
                           if publish_clock else None)
        self._pacer = None
        self.standard = None                 # the standard services (fleet_world.serve)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if run_timer:
            if self.real_time_factor > 0.0:
                period = tick_period(first.publish_rate, self.real_time_factor, SHORTEST_TICK,
                                     LONGEST_TICK)
                self._pacer = Pacer(self.rate, self.real_time_factor, time.monotonic())
            else:
                period = 0.0
            self.create_timer(period, self.tick_callback, clock=steady)
        self.create_timer(max(1.0 / self.publish_rate, PAUSED_CLOCK_PERIOD),
                          self.paused_clock_callback, clock=steady)

    def destroy_node(self) -> None:
        if self.standard is not None:
            self.standard.close()   # its action server (rclpy's destroy_node leaves waitables)
        super().destroy_node()

    # ------------------------------------------------------------------ robots
    def add(self, name: str, robot: VibroSim, spawned_from: str = "") -> None:
        """Robot ``robot`` joins as entity ``name`` (``spawned_from``: its scenario file)."""
        self.robots.append(robot)
        self.entities[name] = robot
        if spawned_from:
            self.spawned[name] = spawned_from

    def remove(self, name: str) -> VibroSim:
        """Entity ``name`` leaves the fleet (the caller destroys the node)."""
        robot = self.entities.pop(name)
        self.spawned.pop(name, None)
        self.robots.remove(robot)
        return robot

    # ------------------------------------------------------------------ stepping
    def advance_to(self, target: int, deadline: float | None = None) -> None:
        """Every robot to step count ``target``, all together in chunks of CHUNK_STEPS:
        running ones step their model, paused ones let the time run on
        (``Stepping.idle_to``); /clock at every publish instant. Returns early, the robots
        still at one step count, once ``time.monotonic()`` passes ``deadline`` [s] after a
        chunk (so a tick always makes progress)."""
        if self.stop_step is not None:
            target = min(target, self.stop_step)
        while self.steps < target:
            end = min(target, self.steps + CHUNK_STEPS, self._next_publish)
            for robot in self.robots:
                if robot.paused:
                    robot.loop.idle_to(end)
                else:
                    robot.loop.advance_to(end)
            self.steps = end
            if end == self._next_publish:
                self._publish_clock()
                self._publish_index += 1
                self._next_publish = publish_step(self._publish_index, self.rate,
                                                  self.publish_rate)
            if deadline is not None and time.monotonic() > deadline:
                break

    def _publish_clock(self) -> None:
        if self._clock_pub is not None:
            self._clock_pub.publish(convert.clock(self.stamp_ns, self._clock_msg))

    @property
    def stamp_ns(self) -> int:
        return stamp_ns(self.steps, self._ns_per_step)

    def tick_callback(self) -> None:
        """Catch every robot up to the wall clock (at factor 0: one publish period per tick),
        working at most TICK_BUDGET of wall time, as a lone sim does; nothing while paused."""
        if self.paused:
            return
        now = time.monotonic()
        deadline = now + TICK_BUDGET
        if self._pacer is None:
            self.advance_to(self._next_publish, deadline)
            return
        target = self._pacer.target(now)
        dropped = self._pacer.drop_backlog(target, self.steps, round(MAX_CATCH_UP * self.rate))
        if dropped:  # the process was stopped or starved: each robot's diagnostics say so
            for robot in self.robots:
                robot.stats.dropped_time += dropped / self.rate
            self.get_logger().warning(
                f"the fleet fell {(target - self.steps) / self.rate:.3f} s of sim time behind "
                f"the wall clock; dropping all but {MAX_CATCH_UP:g} s of it",
                throttle_duration_sec=LOG_THROTTLE)
            target -= dropped
        self.advance_to(target, deadline)
        if self.steps < target:
            for robot in self.robots:
                robot.stats.overruns += 1

    def set_paused(self, paused: bool) -> None:
        """Stop (or restart) the fleet's time; playing again re-anchors the pacing."""
        if self.paused and not paused and self._pacer is not None:
            self._pacer.anchor(time.monotonic(), self.steps)
        self.paused = paused

    def paused_clock_callback(self) -> None:
        """The frozen /clock while paused, so that a node started meanwhile gets a time."""
        if self.paused:
            self._publish_clock()

    @property
    def sim_time(self) -> float:
        """The fleet's sim time [s]."""
        return self.steps / self.rate


def robot_overrides(overrides: list[Parameter] | None) -> list[Parameter]:
    """The parameter overrides of a fleet's robot: ``overrides``, and no /clock (the fleet's)."""
    return list(overrides or []) + [Parameter("publish_clock", value=False)]


def make_robots(count: int, prefix: str = "robot", overrides: list[Parameter] | None = None,
                stopping=lambda: False, **node_kwargs) -> list[VibroSim]:
    """``count`` sims in namespaces /<prefix>1 ... (nothing steps by itself, none publishes
    /clock: the fleet does). ``node_kwargs`` go to every VibroSim (context, ros_argv, ...).
    Raises Stopped (the robots made so far destroyed) once ``stopping()`` is true."""
    if not 1 <= count <= MAX_ROBOTS:
        raise ConfigError(f"--robots must be 1..{MAX_ROBOTS}, got {count}")
    robots = []
    try:
        for i in range(1, count + 1):
            if stopping():
                raise Stopped()
            robots.append(VibroSim(run_timer=False, namespace=f"/{prefix}{i}", in_fleet=True,
                                   parameter_overrides=robot_overrides(overrides),
                                   **node_kwargs))
    except BaseException:
        for robot in robots:
            robot.close()
            robot.destroy_node()
        raise
    return robots


def main(argv: list[str] | None = None) -> int:
    """``fleet [--robots N] [--prefix P] [--duration SEC] [--real-time-factor F] [--ros-args ...]``.

    Exit status 0 when stopped by Ctrl-C/SIGTERM (at any moment, start-up included) or at
    --duration; 2 for bad arguments."""
    argv = list(sys.argv if argv is None else argv)
    parser = ToolParser(
        prog=program_name("fleet"), description="several vibro_ros robots in one process on one clock: "
                                  "namespaces /robot1 ... /robotN, /clock from /vibro_fleet, "
                                  "which serves simulation_interfaces (spawning included).",
        epilog="ROS arguments (a params file for all robots, -p overrides) follow --ros-args; "
               "do not remap __ns (the fleet names the namespaces).")
    parser.add_argument("--robots", type=int, default=2, metavar="N",
                        help=f"number of robots at start (1..{MAX_ROBOTS})")
    parser.add_argument("--prefix", default="robot", help="namespace prefix (default: robot)")
    parser.add_argument("--duration", type=float, default=None, metavar="SEC",
                        help="stop after this much sim time (default: run until Ctrl-C)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="F",
                        help="pace the fleet at this factor (0 = as fast as possible)")
    args = parse_arguments(parser, argv)   # exits 2 on bad ROS arguments
    if not 1 <= args.robots <= MAX_ROBOTS:
        parser.error(f"--robots must be 1..{MAX_ROBOTS}, got {args.robots}")
    reason = prefix_error(args.prefix, args.robots)
    if reason:
        parser.error(reason)
    overrides = []
    if args.real_time_factor is not None:
        overrides.append(Parameter("real_time_factor", value=float(args.real_time_factor)))

    def build(process):
        from vibro_ros.ros.fleet_world import serve
        try:
            robots = make_robots(args.robots, args.prefix, overrides,
                                 stopping=lambda: process.stopping, ros_argv=argv)
        except Stopped:
            return []
        fleet = Fleet(robots)
        serve(fleet, on_quit=process.request_stop)
        return [*robots, fleet]

    def until(nodes):
        if not nodes or args.duration is None or not math.isfinite(args.duration):
            return None   # until a stop signal (--duration inf: the same)
        fleet = nodes[-1]
        fleet.stop_step = round(args.duration * fleet.rate)
        return lambda: fleet.steps >= fleet.stop_step

    # the robots to finish are the fleet's at the end (spawned ones in, deleted ones out)
    return run_process("fleet", argv, build, until=until,
                       close=lambda nodes: close_all(nodes[-1] if nodes else None, []))


PREFIX_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
MAX_PREFIX = 100           # [characters] (a namespace token stays far below rcl's limits)


def prefix_error(prefix: str, robots: int) -> str:
    """Why ``--prefix`` cannot name the robots' namespaces /<prefix>1 .. ('' = it can): a ROS
    name token, a letter or '_' then letters, digits or '_' ('robot-', '', '1robot' and '/abs'
    are not), at most MAX_PREFIX characters."""
    shown = prefix if len(prefix) <= 40 else prefix[:40] + "..."
    if len(prefix) > MAX_PREFIX:
        return f"--prefix is {len(prefix)} characters long, at most {MAX_PREFIX}"
    if not PREFIX_PATTERN.match(prefix):
        return (f"--prefix {shown!r} cannot start a namespace (/{shown}1 ... /{shown}{robots}): "
                "use a letter or '_' followed by letters, digits or '_'")
    return ""


def close_all(fleet: Fleet | None, robots: list[VibroSim]) -> None:
    """Finish every robot's recording and destroy every node: the fleet's robots (spawned
    ones included, deleted ones gone already) and the fleet, or ``robots`` when no fleet was
    made."""
    everyone = [*fleet.robots, fleet] if fleet is not None else list(robots)
    for node in everyone:
        if isinstance(node, VibroSim):
            node.close()
        node.destroy_node()


if __name__ == "__main__":
    sys.exit(main())
