"""The ``vibro_sim`` node: the suspension model as a virtual ROS 2 device (``ros2 run vibro_ros
sim``).

It steps :class:`~vibro_ros.model.stepper.Stepper` at ``physics_rate`` in batches, one batch
per timer tick, catching up to the wall clock times ``real_time_factor`` (0 = as fast as
possible); sim time is the step count, so it is monotonic and never drifts. Every
``1/publish_rate`` of sim time it publishes odom, contact, friction_state, contact_mode,
robot_markers, /clock and (where tf2_msgs exists) /tf, all stamped with sim time. A wrench
command on ``wrench`` is held until ``command_timeout`` of sim time passes. Topic names are
relative, so ``-r __ns:=/robot1`` moves everything (frames become ``robot1/odom``) except
/clock and /tf. See docs/ros_interface.md.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from std_srvs.srv import SetBool, Trigger

from vibro_ros.config import NODE_NAME, Scenario, load_scenario
from vibro_ros.exceptions import SimulationError, VibroError
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.stepper import Stepper
from vibro_ros.process import RosProcess
from vibro_ros.ros import convert, parameters, reports
from vibro_ros.ros.outputs import QOS, SimOutputs
from vibro_ros.ros.pacing import MAX_CATCH_UP, Pacer, RunStats, tick_period

SHORTEST_TICK = 0.001     # [s] wall: pacing timer period limits (see pacing.tick_period)
LONGEST_TICK = 0.02
LATE_FRACTION = 0.5       # a publish later than this fraction of its wall period is late
LOG_THROTTLE = 2.0        # [s] wall between repeated warnings (rejected commands, watchdog)


def default_scenario_path() -> Path:
    """config/default.yaml from the package's share directory, else from the source tree."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            shared = Path(get_package_share_directory("vibro_ros")) / "config" / "default.yaml"
            if shared.is_file():
                return shared
        except PackageNotFoundError:
            pass
    except ImportError:  # pragma: no cover
        pass
    return Path(__file__).resolve().parents[2] / "config" / "default.yaml"


class VibroSim(Node):
    """The sim node. ``scenario`` gives the parameter defaults (config/default.yaml when None);
    ROS parameter overrides win. With ``run_timer=False`` nothing steps by itself: call
    :meth:`advance` (in-process tests). Other keyword arguments go to :class:`Node`."""

    def __init__(self, *, scenario: Scenario | None = None, run_timer: bool = True,
                 **node_kwargs) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        scenario = scenario or load_scenario(default_scenario_path())
        defaults_source = scenario.source
        defaults = parameters.scenario_defaults(scenario)
        parameters.declare(self, defaults, self._parameter_overrides)
        self._flat = parameters.current(self, defaults)
        scenario = parameters.check(self._flat, f"parameters of {self.get_fully_qualified_name()}")
        self.settings = settings = scenario.settings
        self.stepper = Stepper(scenario.params, period=1.0 / settings.physics_rate)
        self.geometry = rest_geometry(scenario.params)
        self.stats = RunStats()
        self.paused = False
        self.fault: str | None = None      # the model failure, if any; cleared by ~/reset
        self._ns_per_step = 1e9 / settings.physics_rate
        self._publish_index = 1            # publish instants: k/publish_rate of sim time, k >= 1
        self._next_publish = self._publish_step(1)
        self._command: tuple[float, float] | None = None   # held external force (paper axes)
        self._command_expiry = 0           # step count at which the watchdog drops it
        self._stop_step: int | None = None
        self._finished: Future | None = None
        self._closed = False

        # (diagnostics first: the recorder takes each channel's QoS from the node's publishers)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "diagnostics", QOS)
        self.outputs = SimOutputs(self, self.geometry, self.stepper.state,
                                  publish_clock=settings.publish_clock, record=settings.record)
        self.odom_frame, self.base_frame = self.outputs.odom_frame, self.outputs.base_frame
        self.create_subscription(WrenchStamped, "wrench", self.wrench_callback, QOS)
        self.create_service(Trigger, "~/reset", self.reset_callback)
        self.create_service(SetBool, "~/pause", self.pause_callback)
        self.add_pre_set_parameters_callback(self.coerce_callback)
        self.add_on_set_parameters_callback(self.parameters_callback)
        self.add_post_set_parameters_callback(self.parameters_applied_callback)

        # Timers run on the steady clock: the sim is the source of /clock, never its client.
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._diag_window = self.stats.window(0.0)
        self._status_window = self.stats.window(0.0)
        self._run_timer = run_timer
        self._tick_timer = self._status_timer = None
        self._pacer: Pacer | None = None
        self._steps_per_tick = self._late_after = 0.0
        self.create_timer(1.0 / settings.diagnostics_rate, self.diagnostics_callback,
                          clock=self._steady)
        self._retime()

        log = self.get_logger()
        if self.get_parameter("use_sim_time").value:
            log.warning("use_sim_time is true, but the sim is the clock source: "
                        "its pacing uses the wall clock regardless")
        fast = " (as fast as possible)" if settings.real_time_factor == 0 else ""
        log.info(f"defaults from {defaults_source} and the ROS parameters: physics "
                 f"{settings.physics_rate:g} Hz, publishing {settings.publish_rate:g} Hz, "
                 f"real-time factor {settings.real_time_factor:g}{fast}, frames "
                 f"{self.odom_frame} -> {self.base_frame}"
                 + (f", recording to {settings.record}" if settings.record else ""))

    # ------------------------------------------------------------------ public API
    @property
    def sim_time(self) -> float:
        """Sim time [s] since the node started (keeps running across resets)."""
        return self.stats.steps / self.settings.physics_rate

    @property
    def sim_time_ns(self) -> int:
        return round(self.stats.steps * self._ns_per_step)

    @property
    def distance(self) -> float:
        """Travel [m] since the node started (all runs between resets)."""
        return self.stats.distance + self.stepper.state.x

    def advance(self, seconds: float) -> None:
        """Step ``seconds`` of sim time now, as fast as possible, publishing on the way."""
        self._advance_to(self.stats.steps + round(seconds * self.settings.physics_rate))

    def stop_after(self, seconds: float) -> Future:
        """A future that completes once sim time reaches ``seconds``; stepping stops there."""
        self._stop_step = round(seconds * self.settings.physics_rate)
        self._finished = Future()
        if self.stats.steps >= self._stop_step:
            self._finished.set_result(self.sim_time)
        return self._finished

    def close(self) -> None:
        """Finish the recording (if any) and log a summary. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        self.outputs.close()
        wall = time.monotonic() - self.stats.start_wall
        cpu = time.process_time() - self.stats.start_cpu
        # After Ctrl-C the context is shut down and /rosout is gone: log to the console only.
        logger = self.get_logger() if self.context.ok() else rclpy.logging.get_logger(
            f"{self.get_logger().name}.exit")
        logger.info(
            f"stopped at sim time {self.sim_time:.3f} s after {wall:.1f} s wall "
            f"({self.sim_time / wall if wall > 0 else 0.0:.2f}x real time, "
            f"CPU {100.0 * cpu / wall if wall > 0 else 0.0:.1f} %); "
            f"travelled {self.distance:.3f} m")

    # ------------------------------------------------------------------ stepping
    def _advance_to(self, target: int) -> None:
        """Step the physics up to step count ``target``, publishing at each publish instant."""
        stats, stepper = self.stats, self.stepper
        if self._stop_step is not None:
            target = min(target, self._stop_step)
        counts = stats.mode_steps
        step = stepper.step
        zero = (0.0, 0.0)
        while stats.steps < target and self.fault is None:
            end = min(target, self._next_publish)
            force = self._command
            if force is not None:
                if stats.steps >= self._command_expiry:
                    self._expire_command()
                    force = None
                else:
                    end = min(end, self._command_expiry)
            force = force or zero
            start = stepper.time
            try:
                for _ in range(end - stats.steps - 1):
                    step(force, record=False)
                    counts[stepper.mode] += 1
                state = step(force)
            except SimulationError as exc:
                stats.steps += round((stepper.time - start) / stepper.period)
                self._fail(exc)
                break
            counts[state.mode] += 1
            stats.steps = end
            if end == self._next_publish:
                self._publish(state)
        if self._stop_step is not None and stats.steps >= self._stop_step:
            if self._finished is not None and not self._finished.done():
                self._finished.set_result(self.sim_time)
            if self._tick_timer is not None:
                self._tick_timer.cancel()  # nothing left to step (at factor 0 it would spin)

    def _fail(self, exc: SimulationError) -> None:
        """The model reached a state it does not define: stop stepping until ~/reset."""
        self.fault = str(exc)
        if self._finished is not None and not self._finished.done():
            self._finished.set_result(self.sim_time)  # a scripted run ends here (exit status 1)
        self.get_logger().error(f"model failure at sim time {self.sim_time:.3f} s: {exc}; "
                                "stepping stopped, call ~/reset to restart from rest")

    def tick_callback(self) -> None:
        """Pacing timer: catch the physics up to the wall clock (or step a batch at factor 0)."""
        if self.paused or self.fault is not None:
            return
        if self.settings.real_time_factor == 0.0:
            # One publish period per tick: between ticks the executor serves commands and
            # the nodes that run on /clock, so they see every publish instant.
            self._advance_to(self._next_publish)
            return
        pacer, stats = self._pacer, self.stats
        now = time.monotonic()
        backlog = pacer.target(now) - stats.steps
        if backlog > 2 * self._steps_per_tick:
            stats.overruns += 1
            limit = round(MAX_CATCH_UP * self.settings.physics_rate)
            if backlog > limit:
                stats.dropped_time += (backlog - limit) / self.settings.physics_rate
                pacer.anchor_steps -= backlog - limit
                self.get_logger().warning(
                    f"physics fell {backlog / self.settings.physics_rate:.3f} s of sim time behind "
                    f"the wall clock; dropping all but {MAX_CATCH_UP:g} s of it",
                    throttle_duration_sec=LOG_THROTTLE)
        self._advance_to(pacer.target(now))

    def _publish(self, state) -> None:
        self.outputs.publish(state, round(self.stats.steps * self._ns_per_step))
        if self._tick_timer is not None and self._pacer is not None:
            late = time.monotonic() - self._pacer.due(self.stats.steps)
            self.stats.latency(late, self._late_after, self._diag_window)
        self._publish_index += 1
        self._next_publish = self._publish_step(self._publish_index)

    def _publish_step(self, index: int) -> int:
        """Step count of publish instant ``index``: first step at or after index/publish_rate."""
        return math.ceil(index * self.settings.physics_rate / self.settings.publish_rate - 1e-9)

    def _retime(self) -> None:
        """(Re)start the pacing and status timers for the current settings."""
        s = self.settings
        if self._tick_timer is not None:
            self.destroy_timer(self._tick_timer)
            self._tick_timer = None
        if self._run_timer:
            if s.real_time_factor > 0.0:
                period = tick_period(s.publish_rate, s.real_time_factor, SHORTEST_TICK,
                                     LONGEST_TICK)
                self._steps_per_tick = period * s.real_time_factor * s.physics_rate
                self._late_after = LATE_FRACTION / (s.publish_rate * s.real_time_factor)
                # Anchor on the last publish instant so that ticks fall on publish instants.
                last = self._publish_step(self._publish_index - 1)
                self._pacer = Pacer(s.physics_rate, s.real_time_factor, time.monotonic(), last)
            else:
                period = 0.0
                self._pacer = None
            self._tick_timer = self.create_timer(period, self.tick_callback, clock=self._steady)
        if self._status_timer is not None:
            self.destroy_timer(self._status_timer)
            self._status_timer = None
        if s.status_period > 0.0:
            self._status_timer = self.create_timer(s.status_period, self.status_callback,
                                                   clock=self._steady)

    # ------------------------------------------------------------------ commands
    def wrench_callback(self, msg: WrenchStamped) -> None:
        """A wrench command: validate, then hold it until command_timeout of sim time passes."""
        self.stats.commands += 1
        self.outputs.record("wrench", msg, self.sim_time_ns)
        force, reason = convert.wrench_to_force(msg, self.settings.max_force)
        if force is None:
            total = self.stats.reject(reason.partition(":")[0])
            self.get_logger().warning(f"rejected wrench command ({total} rejected so far): "
                                      f"{reason}", throttle_duration_sec=LOG_THROTTLE)
            return
        self._command = force
        self._command_expiry = self.stats.steps + max(
            1, round(self.settings.command_timeout * self.settings.physics_rate))

    def _expire_command(self) -> None:
        self._command = None
        self.stats.watchdog_timeouts += 1
        self.get_logger().info(f"no wrench command for {self.settings.command_timeout:g} s of "
                               "sim time: external force back to zero",
                               throttle_duration_sec=LOG_THROTTLE)

    def reset_callback(self, request: Trigger.Request,
                       response: Trigger.Response) -> Trigger.Response:
        """~/reset: the model back to rest (sim time keeps running; the command is dropped)."""
        self.stats.distance += self.stepper.state.x
        self.stepper.reset()
        self._command = None
        self.stats.resets += 1
        cleared, self.fault = self.fault, None
        if cleared and self._pacer is not None:
            self._retime()  # re-anchor the pacing: no catching up on the time it was stopped
        response.success = True
        response.message = (f"model reset to rest at sim time {self.sim_time:.6f} s"
                            + (f" (cleared the failure: {cleared})" if cleared else ""))
        self.get_logger().info(response.message)
        return response

    def pause_callback(self, request: SetBool.Request,
                       response: SetBool.Response) -> SetBool.Response:
        """~/pause: true stops stepping (sim time and /clock stand still), false resumes."""
        was = self.paused
        self.paused = bool(request.data)
        if was and not self.paused:
            self._retime()  # re-anchor the pacing on the wall clock
        response.success = True
        response.message = (f"{'paused' if self.paused else 'running'} at sim time "
                            f"{self.sim_time:.6f} s"
                            + ("" if was != self.paused else " (unchanged)"))
        return response

    # ------------------------------------------------------------------ parameters
    def coerce_callback(self, changes: list[Parameter]) -> list[Parameter]:
        """Integers for floating-point parameters become floats (``ros2 param set ... 25``)."""
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.type_ == Parameter.Type.INTEGER and isinstance(self._flat.get(p.name), float)
                else p for p in changes]

    def parameters_callback(self, changes: list[Parameter]) -> SetParametersResult:
        """Validate a run-time parameter change; refuse it with the reason."""
        changes = [p for p in changes if p.name in self._flat]
        if not changes:
            return SetParametersResult(successful=True)
        scenario, reason = parameters.check_change(self._flat, changes)
        return SetParametersResult(successful=scenario is not None, reason=reason)

    # Every refused set is counted and logged, whether rclpy refused it (read-only, range,
    # type, undeclared) or parameters_callback did.
    def set_parameters(self, parameter_list: list[Parameter]) -> list[SetParametersResult]:
        try:
            results = super().set_parameters(parameter_list)
        except ParameterNotDeclaredException as exc:
            self._refused(str(exc))
            raise
        for result in results:
            if not result.successful:
                self._refused(result.reason)
        return results

    def set_parameters_atomically(self, parameter_list: list[Parameter]) -> SetParametersResult:
        try:
            result = super().set_parameters_atomically(parameter_list)
        except ParameterNotDeclaredException as exc:
            self._refused(str(exc))
            raise
        if not result.successful:
            self._refused(result.reason)
        return result

    def _refused(self, reason: str) -> None:
        self.stats.refused_parameters += 1
        self.get_logger().warning(f"refused parameter change ({self.stats.refused_parameters} so "
                                  f"far): {reason}")

    def parameters_applied_callback(self, changes: list[Parameter]) -> None:
        """Apply an accepted change: new excitation now, new settings from now on."""
        changes = [p for p in changes if p.name in self._flat]
        if not changes:
            return
        for p in changes:
            is_float = isinstance(self._flat[p.name], float)
            self._flat[p.name] = float(p.value) if is_float else p.value
        scenario = parameters.check(self._flat)
        old, self.settings = self.settings, scenario.settings
        if scenario.params.excitation != self.stepper.params.excitation:
            self.stepper.set_excitation(scenario.params.excitation)
        if (old.real_time_factor, old.status_period) != (self.settings.real_time_factor,
                                                         self.settings.status_period):
            self._retime()
        self.get_logger().info("parameters changed: "
                               + ", ".join(f"{p.name}={p.value!r}" for p in changes))

    # ------------------------------------------------------------------ reporting
    def condition(self) -> reports.Condition:
        return reports.Condition(sim_time=self.sim_time, distance=self.distance, paused=self.paused,
                                 fault=self.fault, command_active=self._command is not None)

    def diagnostics_callback(self) -> None:
        """diagnostics (wall time): achieved factor, overruns, late publishes, commands, modes."""
        now = self.stats.window(self.distance)
        status = reports.diagnostic_status(
            self.stats, self._diag_window, now, self.settings, self.condition(),
            name=f"{self.get_fully_qualified_name()}: simulation",
            hardware_id=f"vibro_ros sim {self.get_namespace()}")
        msg = DiagnosticArray(status=[status])
        convert.to_stamp(self.sim_time_ns, msg.header.stamp)
        self._diagnostics_pub.publish(msg)
        self.outputs.record("diagnostics", msg, self.sim_time_ns)
        self._diag_window = now

    def status_callback(self) -> None:
        """The one-line status log: sim time, travel, mean speed, mode shares, real-time factor."""
        now = self.stats.window(self.distance)
        self.get_logger().info(reports.status_line(self._status_window, now, self.settings,
                                                   self.condition()))
        self._status_window = now


def _events_executor():
    from rclpy.experimental import EventsExecutor

    return EventsExecutor()


EXECUTORS = {"single": SingleThreadedExecutor, "events": _events_executor}


def main(argv: list[str] | None = None) -> int:
    """``sim [--duration SEC] [--real-time-factor F] [--executor E] [--ros-args ...]``.

    Exit status 0 when stopped by Ctrl-C/SIGTERM or at --duration; 1 if the model failed
    during a --duration run (without auto_reset); 2 for bad ROS arguments, a bad parameter,
    scenario or record path."""
    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="sim",
        description="vibro_ros virtual device: steps the suspension model in real time and "
                    "publishes odom, contact, friction_state, contact_mode, robot_markers, "
                    "diagnostics and /clock; subscribes wrench.",
        epilog="ROS arguments follow --ros-args, e.g. --ros-args --params-file "
               "config/default.yaml -p excitation.x.amplitude:=0.0 -r __ns:=/robot1")
    parser.add_argument("--duration", type=float, default=None, metavar="SEC",
                        help="stop after this much sim time (default: run until Ctrl-C; "
                             "inf: the same)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="F",
                        help="override the real_time_factor parameter (0 = as fast as possible)")
    parser.add_argument("--executor", choices=sorted(EXECUTORS), default="single",
                        help="rclpy executor: 'single' (SingleThreadedExecutor, default) or "
                             "'events' (rclpy.experimental.EventsExecutor: usually less CPU, "
                             "see docs/performance.md)")
    args = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    if args.duration is not None and not args.duration >= 0:
        parser.error(f"--duration must be >= 0, got {args.duration}")
    if args.duration == math.inf:
        args.duration = None
    overrides = []
    if args.real_time_factor is not None:
        overrides.append(Parameter("real_time_factor", value=float(args.real_time_factor)))
    node = None
    try:
        with RosProcess("sim", argv) as process:
            try:
                node = VibroSim(parameter_overrides=overrides)
                executor = EXECUTORS[args.executor]()
                executor.add_node(node)
                done = node.stop_after(args.duration) if args.duration is not None else None
                process.spin(executor, until=done.done if done is not None else None)
                if node.fault is not None and done is not None:
                    return 1
            except (KeyboardInterrupt, ExternalShutdownException):
                pass
            finally:
                if node is not None:
                    node.close()
                    node.destroy_node()
    except VibroError as exc:  # bad ROS arguments, parameter or scenario, unusable record path
        print(f"sim: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
