"""Several robots in one process on one clock: ``ros2 run vibro_ros fleet --robots 3``.

Separately started sims each count their own sim time from their own start, so their stamps
disagree with each other and with the one /clock. The fleet instead builds one
:class:`~vibro_ros.ros.sim_node.VibroSim` per robot (namespaces ``/robot1`` ... ``/robotN``,
frames ``robot1/odom`` ...), paces them all with one :class:`Pacer` on one step count and lets
only the first publish /clock, so every robot's stamps are the same sim time as /clock. Each
robot keeps its own topics, parameters and services: ``~/reset`` resets that robot, and
``~/pause`` freezes that robot while the fleet's time runs on (it keeps publishing its frozen
state with the current stamps; a lone sim's pause stops its time instead). The robots share
the physics and publish rates and the fleet's real-time factor (``--real-time-factor`` or
robot 1's ``real_time_factor`` at start).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.exceptions import ConfigError
from vibro_ros.process import parse_arguments, run_process
from vibro_ros.ros.pacing import MAX_CATCH_UP, Pacer, tick_period
from vibro_ros.ros.sim_node import LOG_THROTTLE, LONGEST_TICK, SHORTEST_TICK, TICK_BUDGET, VibroSim
from vibro_ros.ros.stepping import CHUNK_STEPS

FLEET_NODE = "vibro_fleet"


class Fleet(Node):
    """Paces ``robots`` (VibroSim nodes made with ``run_timer=False``) on one step count.

    With ``run_timer=False`` nothing steps by itself: call :meth:`advance_to` (tests)."""

    def __init__(self, robots: list[VibroSim], *, run_timer: bool = True, **node_kwargs) -> None:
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
        self.robots = robots
        self.steps = 0                       # the fleet's sim time [physics steps]
        self.rate = first.physics_rate
        self.real_time_factor = first.real_time_factor
        self._steps_per_publish = first.physics_rate / first.publish_rate
        self._pacer = None
        if run_timer:
            steady = Clock(clock_type=ClockType.STEADY_TIME)
            if self.real_time_factor > 0.0:
                period = tick_period(first.publish_rate, self.real_time_factor, SHORTEST_TICK,
                                     LONGEST_TICK)
                self._pacer = Pacer(self.rate, self.real_time_factor, time.monotonic())
            else:
                period = 0.0
            self.create_timer(period, self.tick_callback, clock=steady)

    def advance_to(self, target: int, deadline: float | None = None) -> None:
        """Every robot to step count ``target``, all together in chunks of CHUNK_STEPS:
        running ones step their model, paused ones let the time run on
        (``Stepping.idle_to``). Returns early, the robots still at one step count, once
        ``time.monotonic()`` passes ``deadline`` [s] after a chunk (so a tick always
        makes progress)."""
        while self.steps < target:
            end = min(target, self.steps + CHUNK_STEPS)
            for robot in self.robots:
                if robot.paused:
                    robot.loop.idle_to(end)
                else:
                    robot.loop.advance_to(end)
            self.steps = end
            if deadline is not None and time.monotonic() > deadline:
                break

    def tick_callback(self) -> None:
        """Catch every robot up to the wall clock (at factor 0: one publish period per tick),
        working at most TICK_BUDGET of wall time, as a lone sim does."""
        now = time.monotonic()
        deadline = now + TICK_BUDGET
        if self._pacer is None:
            self.advance_to(math.ceil(self.steps + self._steps_per_publish - 1e-9), deadline)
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

    @property
    def sim_time(self) -> float:
        """The fleet's sim time [s]."""
        return self.steps / self.rate


def make_robots(count: int, prefix: str = "robot", overrides: list[Parameter] | None = None,
                **node_kwargs) -> list[VibroSim]:
    """``count`` sims in namespaces /<prefix>1 ... (nothing steps by itself); only the first
    publishes /clock. ``node_kwargs`` go to every VibroSim (context, ros_argv, ...)."""
    robots = []
    for i in range(1, count + 1):
        params = list(overrides or [])
        if i > 1:
            params.append(Parameter("publish_clock", value=False))
        robots.append(VibroSim(run_timer=False, namespace=f"/{prefix}{i}",
                               parameter_overrides=params, **node_kwargs))
    return robots


def main(argv: list[str] | None = None) -> int:
    """``fleet [--robots N] [--prefix P] [--duration SEC] [--real-time-factor F] [--ros-args ...]``.

    Exit status 0 when stopped by Ctrl-C/SIGTERM or at --duration; 2 for bad arguments."""
    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="fleet", description="several vibro_ros robots in one process on one clock: "
                                  "namespaces /robot1 ... /robotN, /clock from the first.",
        epilog="ROS arguments (a params file for all robots, -p overrides) follow --ros-args; "
               "do not remap __ns (the fleet names the namespaces).")
    parser.add_argument("--robots", type=int, default=2, metavar="N", help="number of robots")
    parser.add_argument("--prefix", default="robot", help="namespace prefix (default: robot)")
    parser.add_argument("--duration", type=float, default=None, metavar="SEC",
                        help="stop after this much sim time (default: run until Ctrl-C)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="F",
                        help="pace the fleet at this factor (0 = as fast as possible)")
    args = parse_arguments(parser, argv)   # exits 2 on bad ROS arguments
    if args.robots < 1:
        parser.error(f"--robots must be >= 1, got {args.robots}")
    overrides = []
    if args.real_time_factor is not None:
        overrides.append(Parameter("real_time_factor", value=float(args.real_time_factor)))

    def build(process):
        robots = make_robots(args.robots, args.prefix, overrides, ros_argv=argv)
        return [*robots, Fleet(robots)]

    def until(nodes):
        fleet = nodes[-1]
        if args.duration is None:
            return None
        stop = round(args.duration * fleet.rate)
        for robot in fleet.robots:
            robot.loop.stop_step = stop
        return lambda: fleet.steps >= stop

    return run_process("fleet", argv, build, until=until,
                       finish=lambda node: node.close() if isinstance(node, VibroSim) else None)

if __name__ == "__main__":
    sys.exit(main())
