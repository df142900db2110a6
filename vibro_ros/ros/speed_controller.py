"""The ``speed_controller`` node: cmd_vel speed control of the vibration-driven robot
(``ros2 run vibro_ros speed_controller``).

A mobile robot's base controller for a robot without wheels: it takes the forward speed from
``cmd_vel`` (geometry_msgs/Twist, ``linear.x``), plans the excitation that walks the robot at
that speed from its speed map (vibro_ros.control: computed at start or read from a
``vibro-sweep`` CSV), closes the loop on the speed measured from ``odom`` (or the lab's
``tracked_pose``: ``position_source``) over whole excitation periods, and drives the sim by
setting its generator parameters (``excitation.x.*``, ``excitation.y.*``) with one
SetParametersAtomically call per change: the force is then made inside the sim, in sim time,
exact at any real-time factor and independent of DDS latency. With the unbalanced exciter (the
scenario's ``excitation.model: unbalanced``, or a rotor map) it commands the rotor speed on
``commands`` instead (vibro_ros.ros.rotor_output). This node only translates between ROS and
the pure control package.

Names are relative (``cmd_vel``, ``odom``, ``commands``, ``<sim>/set_parameters_atomically``), so the node
works in the robot's namespace; its loop runs on the node clock (sim time with
``use_sim_time:=true``). Reference: docs/speed_control.md.

Start-up: a robot must not move before it is told to. A node that has to compute its speed map
(seconds) first holds the robot (the stop gait, sent as soon as the sim's service is there),
computes the map in a worker thread while it spins, and reports "not ready" on diagnostics
until the map is in; cmd_vel received meanwhile is kept and followed from then on.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.config import Scenario, load_scenario
from vibro_ros.control import Gait, Plan, Planner, SpeedLoop, SpeedMap
from vibro_ros.control.speed_map import scenario_map as compute_speed_map  # tests replace it
from vibro_ros.exceptions import ConfigError
from vibro_ros.process import log_summary, parse_arguments, run_process
from vibro_ros.ros.parameters import default_scenario_path
from vibro_ros.ros.parameter_output import ParameterOutput
from vibro_ros.ros.rotor_output import RotorOutput
from vibro_ros.ros.twin_worker import TwinWorker
from vibro_ros.ros.speed_parameters import (GAINS, LEASE_SETTING, ROTOR_GAINS,
                                            declare_parameters)
from vibro_ros.ros.speed_report import (Counters, Snapshot, command_error, twin_values,
                                        diagnostic_status)

NODE_NAME = "speed_controller"
DIAGNOSTICS_TOPIC = "/diagnostics"   # absolute, as the sim's
LOG_THROTTLE = 2.0                   # [s] wall between repeated warnings
ODOM_DEPTH = 10    # a controller that lags a fast sim works on the latest odom, not old ones
MAP_POLL = 0.05                      # [s] wall between looks at the map's worker thread
LATENCY_LIMIT = 0.5                  # [s] the most a position message may lag the node clock
# [m] |position.x| beyond this is no travel but a broken odometry: ignored (1e308 would
# overflow the loop's speed estimate)
ODOM_LIMIT = 1e9
# What the loop may measure the position with (the topic and its type): the sim's ground
# truth, or the lab's tracked pose (its header stamp is the sampling time, before latency).
POSITION_SOURCES = {"odom": Odometry, "tracked_pose": PoseWithCovarianceStamped}


class SpeedController(Node):
    """The controller node (see the module docstring).

    Parameters
    ----------
    speed_map : SpeedMap, optional
        A map to use instead of the ``speed_map`` file or a computation at start (tests and
        programs that already have one).
    **node_kwargs
        Passed to rclpy's Node (``context``, ``namespace``, ``parameter_overrides`` ...).
    """

    def __init__(self, *, speed_map: SpeedMap | None = None, **node_kwargs) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        declare_parameters(self)
        self.counters = Counters()
        # before the map: a bad sim name fails at once
        self.parameter_output = ParameterOutput(self, self.get_parameter("sim").value,
                                                self.counters,
                                                self.get_parameter(LEASE_SETTING).value)
        self.sim_service = self.parameter_output.service
        self.target = 0.0
        self._last_command_ns: int | None = None
        self.speed_map: SpeedMap | None = None
        self.planner: Planner | None = None
        self.loop: SpeedLoop | None = None
        self.failure: str | None = None        # why the map could not be used (exit 2)
        self._computed: SpeedMap | BaseException | None = None   # the worker's result
        self._worker: threading.Thread | None = None
        self._map_timer = None                 # polls the worker (wall time) until it is done
        log = self.get_logger()
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                      QoSProfile(depth=10))
        ready, scenario = self._speed_map(speed_map)
        rotors = (ready.rotors is not None if ready is not None
                  else scenario.params.excitation.model == "unbalanced")
        self.rotor_output = (RotorOutput(self, self.get_parameter("rotor_command_rate").value)
                             if rotors else None)
        self._twin_base = self._twin_of(scenario) if rotors else None
        self.twin: TwinWorker | None = None
        if ready is None:
            # hold the robot first: the stop gait of the scenario's generator (omega kept)
            self.plan = Plan(Gait.held(scenario.params), 0.0)
        else:
            self._use_map(ready)
        self._wanted = self.plan.gait          # what the sim should run
        self.create_subscription(Twist, "cmd_vel", self.cmd_vel_callback, QoSProfile(depth=10))
        source = self.get_parameter("position_source").value
        if source not in POSITION_SOURCES:
            raise ConfigError(f"parameter position_source: {source!r} is none of "
                              f"{', '.join(POSITION_SOURCES)}")
        self.create_subscription(POSITION_SOURCES[source], source, self.odom_callback,
                                 QoSProfile(depth=ODOM_DEPTH))
        timeout = self.get_parameter("command_timeout").value
        self.create_timer(min(0.05, timeout / 4.0), self.watchdog_callback)
        self.create_timer(1.0 / self.get_parameter("diagnostics_rate").value,
                          self.diagnostics_callback, clock=Clock(clock_type=ClockType.STEADY_TIME))
        if ready is None:
            log.info(f"holding the robot stopped while the speed map of {scenario.source} is "
                     f"computed (driving {self._output_name}) ...")
            # a wall-time poll, not a guard condition: rclpy's EventsExecutor has none
            self._map_timer = self.create_timer(MAP_POLL, self._map_computed,
                                                clock=Clock(clock_type=ClockType.STEADY_TIME))
            self._worker = threading.Thread(target=self._compute, args=(scenario,),
                                            name="speed_map", daemon=True)
            self._worker.start()

    @property
    def _output_name(self) -> str:
        return f"the rotors on {self.rotor_output.topic}" if self.rotor_output else self.sim_service

    @property
    def ready(self) -> bool:
        """True once the speed map is in (the node follows cmd_vel from then on)."""
        return self.loop is not None

    # ------------------------------------------------------------------ set-up
    def _speed_map(self, given: SpeedMap | None) -> tuple[SpeedMap | None, Scenario | None]:
        """(map, scenario): the given map, the ``speed_map`` file's, or (None, the scenario)
        when the map has to be computed."""
        if given is not None:
            return given, None
        scenario = load_scenario(self.get_parameter("scenario").value
                                 or default_scenario_path())
        path = self.get_parameter("speed_map").value
        if path:
            return SpeedMap.load(Path(path), scenario.params), scenario
        return None, scenario

    def _twin_of(self, scenario: Scenario | None):
        """The rotor loop's twin (the scenario's robot), None when ``rotor_twin`` is off."""
        if not self.get_parameter("rotor_twin").value:
            return None
        scenario = scenario or load_scenario(self.get_parameter("scenario").value
                                             or default_scenario_path())
        return scenario.params if scenario.params.excitation.model == "unbalanced" else None

    def _use_map(self, speed_map: SpeedMap) -> None:
        """Plan with ``speed_map`` from now on; ConfigError if no gait of it walks."""
        try:
            planner = Planner(speed_map)
        except ValueError as exc:      # a map with no gait that walks
            raise ConfigError(str(exc)) from None
        self.speed_map, self.planner = speed_map, planner
        gains = ({kw: self.get_parameter(name).value for name, (kw, _, _) in ROTOR_GAINS.items()}
                 if planner.rotors is not None else
                 {name: self.get_parameter(name).value for name in GAINS})
        self.loop = SpeedLoop(planner, twin=self._twin_base, **gains)
        if self.loop.twin is not None:
            self.twin = TwinWorker(self.loop.twin, time.monotonic)
        self.plan = self.loop.state.plan
        self._wanted = self.plan.gait
        v_min, v_max = planner.reachable
        took = f" in {speed_map.wall_time:.1f} s" if math.isfinite(speed_map.wall_time) else ""
        self.get_logger().info(f"speed map {speed_map.source}{took}: reachable {v_min:.4f} .. "
                               f"{v_max:.4f} m/s; driving {self._output_name}")

    def _compute(self, scenario: Scenario) -> None:
        """The worker thread: compute the map; the executor takes it (``_map_computed``)."""
        try:
            result: SpeedMap | BaseException = compute_speed_map(scenario)
        except Exception as exc:  # handed to the executor thread, which reports it
            result = exc
        self._computed = result   # one reference assignment: atomic under the GIL

    def _map_computed(self) -> None:
        """In the executor: take the worker's map (or its failure) and follow the target."""
        result = self._computed
        if result is None:
            return
        self._computed = None
        self._map_timer.cancel()   # (destroying a timer inside its own callback is refused)
        try:
            if isinstance(result, BaseException):
                raise ConfigError(f"speed map of the scenario: {result}")
            self._use_map(result)
        except ConfigError as exc:
            self.failure = str(exc)
            self.get_logger().error(f"{exc}: the robot stays stopped")
            return
        self._send()
        # the target received meanwhile is taken by the loop at the next odom


    # ------------------------------------------------------------------ inputs
    def cmd_vel_callback(self, msg: Twist) -> None:
        """A new target speed, or a refusal (the previous target stays until its timeout)."""
        self.counters.commands += 1
        reason = command_error(msg)
        if reason:
            self.counters.commands_refused += 1
            self.get_logger().warning(f"cmd_vel refused ({self.counters.commands_refused} so "
                                      f"far): {reason}", throttle_duration_sec=LOG_THROTTLE)
            return
        self.target = float(msg.linear.x)      # taken by the loop at the next odom
        self._last_command_ns = self.get_clock().now().nanoseconds

    def odom_callback(self, msg: Odometry | PoseWithCovarianceStamped) -> None:
        """One measurement (odom or the tracked pose: ``position_source``): the loop's next
        plan. A position that is not finite (or beyond any travel, ODOM_LIMIT) is ignored and
        counted: it used to end the node."""
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.counters.odom += 1
        x = msg.pose.pose.position.x
        if not (math.isfinite(x) and abs(x) <= ODOM_LIMIT):
            self.counters.odom_refused += 1
            self.get_logger().warning(
                f"position ignored ({self.counters.odom_refused} so far): position.x = {x!r} m is "
                f"not a finite travel within {ODOM_LIMIT:g} m", throttle_duration_sec=LOG_THROTTLE)
            return
        if self.loop is not None:     # else: held stopped until the map is in
            # the plan goes out now: the tracked pose's stamp is its latency earlier (a node
            # clock further off than LATENCY_LIMIT is not the stamps' clock: use_sim_time off)
            now = self.get_clock().now().nanoseconds * 1e-9
            now = now if 0.0 <= now - t <= LATENCY_LIMIT else t
            self._set_plan(self.loop.update(t, msg.pose.pose.position.x, self.target, now))
            if self.twin is not None:
                self.twin.poll(self.loop)

    def watchdog_callback(self) -> None:
        """Command timeout (node clock) and retries of a pending parameter set."""
        now = self.get_clock().now().nanoseconds
        if self._last_command_ns == 0 and now > 0:
            # a cmd_vel taken before the first /clock (sim time 0): its age counts from the
            # clock's start, not from 0 (it timed out at once when the clock came)
            self._last_command_ns = now
        if self._last_command_ns is not None:
            age = (now - self._last_command_ns) * 1e-9
            if age > self.get_parameter("command_timeout").value:
                self._last_command_ns = None
                self.counters.command_timeouts += 1
                if self.target != 0.0:
                    self.get_logger().warning(
                        f"no cmd_vel for {age:.2f} s: stopping (command timeout number "
                        f"{self.counters.command_timeouts})", throttle_duration_sec=LOG_THROTTLE)
                self.target = 0.0
                if self.loop is not None:
                    self.loop.reset()         # stop now, not at the next odom
                    self._set_plan(self.loop.state.plan)
        self._send()

    # ------------------------------------------------------------------ outputs
    def _set_plan(self, plan: Plan) -> None:
        if plan is self.plan:
            return
        if plan.reason and plan.reason != self.plan.reason:
            self.get_logger().warning(f"target {self.target:g} m/s: {plan.reason}",
                                      throttle_duration_sec=LOG_THROTTLE)
        self.plan = plan
        self._wanted = plan.gait
        self._send()

    def _send(self) -> None:
        """Ask the sim for the wanted gait (vibro_ros.ros.parameter_output; rotors: the wanted
        speed on ``commands`` now, and re-sent at the steady rate)."""
        if self.rotor_output is not None:
            if self.rotor_output.wanted != self._wanted:
                self.rotor_output.send(self._wanted)
            return
        self.parameter_output.send(self._wanted)

    def diagnostics_callback(self) -> None:
        """/diagnostics (wall time): target, measured speed, gait, saturation, range."""
        self._send()
        status = diagnostic_status(
            self.snapshot(), name=f"{self.get_fully_qualified_name()}: speed control",
            hardware_id=f"vibro_ros speed_controller {self.get_namespace()}")
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_pub.publish(msg)

    def snapshot(self) -> Snapshot:
        """The state reported on diagnostics."""
        if self.loop is None:   # holding the robot while the map is computed
            request, measured, reachable = 0.0, None, (math.nan, math.nan)
            source, gaits, seconds = "computing", 0, math.nan
        else:
            state = self.loop.state
            request, measured, reachable = state.request, state.measured, self.planner.reachable
            source = self.speed_map.source
            gaits, seconds = len(self.speed_map), self.speed_map.wall_time
        out = self.rotor_output
        gait = ({"rotor_speed_command": 0.0 if self.plan.gait.is_stop else self.plan.gait.omega}
                if out is not None else self.plan.gait.parameters())
        applied = (out.wanted == self.plan.gait and out.matched if out is not None
                   else self.parameter_output.applied == self.plan.gait)
        return Snapshot(
            target=self.target, request=request, measured=measured,
            gait=gait, applied=applied,
            saturated=self.plan.saturated, reason=self.plan.reason,
            reachable=reachable, map_source=source, map_gaits=gaits, map_seconds=seconds,
            ready=self.ready, failure=self.failure or "", rotors=out is not None,
            command_active=self._last_command_ns is not None,
            sim_ready=out.matched if out is not None else self.parameter_output.ready,
            counters=replace(self.counters, rotor_commands=out.sent if out is not None else 0),
            twin=twin_values(self.twin, self.loop))

    def destroy_node(self) -> None:
        if self.twin is not None:
            self.twin.close()
        super().destroy_node()

    def summary(self) -> str:
        c = self.counters
        rotors = (f", {self.rotor_output.sent} rotor speed commands"
                  if self.rotor_output is not None else "")
        return (f"{c.commands} cmd_vel ({c.commands_refused} refused), {c.command_timeouts} "
                f"timeouts, {c.parameter_sets} excitation changes sent "
                f"({c.parameter_sets_refused} refused){rotors}")


def main(argv: list[str] | None = None) -> int:
    """``speed_controller [--ros-args ...]``: run until Ctrl-C/SIGTERM (exit status 0); 2 for
    bad arguments, parameters or speed map."""
    argv = list(sys.argv if argv is None else argv)
    parser = ToolParser(
        prog=program_name("speed_controller"),
        description="Speed control of the vibro_ros robot: cmd_vel (linear.x) in, the sim's "
                    "excitation parameters (or its rotor speed commands) out, closed on odom "
                    "or the tracked pose; reports on /diagnostics.",
        epilog="Parameters: sim (default vibro_sim), scenario, speed_map, command_timeout "
               "(0.5 s), diagnostics_rate (1 Hz), position_source (odom | tracked_pose), "
               "rotor_command_rate (20 Hz), rotor_twin (true). Example: speed_controller "
               "--ros-args "
               "-p use_sim_time:=true -r __ns:=/robot1")
    parse_arguments(parser, argv)   # exits 2 on bad ROS arguments

    def exit_status(built) -> int:
        # a computed map that cannot drive stops the spin: one line, exit 2
        if built[0].failure:
            raise ConfigError(built[0].failure)
        return 0

    # 2: bad parameter or speed map
    return run_process(NODE_NAME, argv, lambda process: SpeedController(), finish=log_summary,
                       exit_status=exit_status,
                       until=lambda built: lambda: built[0].failure is not None)


if __name__ == "__main__":
    sys.exit(main())
