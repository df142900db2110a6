"""The ``vibro_sim`` node: the suspension model as a virtual ROS 2 device (``ros2 run vibro_ros
sim``).

It steps :class:`~vibro_ros.model.stepper.Stepper` at ``physics_rate`` in batches, one batch
per timer tick, catching up to the wall clock times ``real_time_factor`` (0 = as fast as
possible); sim time is the step count, so it is monotonic and never drifts. Every
``1/publish_rate`` of sim time it publishes odom, contact, friction_state, contact_mode,
robot_markers, /clock and /tf, all stamped with sim time. A wrench
command on ``wrench`` is held until ``command_timeout`` of sim time passes. Topic names are
relative, so ``-r __ns:=/robot1`` moves everything (frames become ``robot1/odom``) except
/clock, /tf and /diagnostics. The stepping loop and the fault state are in ros/stepping.py,
run-time parameter sets in ros/parameter_sets.py. See docs/ros_interface.md.
"""

from __future__ import annotations

import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future
from std_srvs.srv import SetBool, Trigger

from vibro_ros.config import NODE_NAME, Scenario, load_scenario
from vibro_ros.model import Outcome
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.stepper import Stepper
from vibro_ros.ros import convert, parameters, reports
from vibro_ros.ros.lease import LEASE_SETTING, SAFE_GAIT, ExcitationLease, grants
from vibro_ros.ros.outputs import QOS, SimOutputs
from vibro_ros.ros.pacing import MAX_CATCH_UP, Pacer, RunStats, Throttle, tick_period
from vibro_ros.ros.live_view import LiveView
from vibro_ros.ros.robot_model import Frames, robot_model
from vibro_ros.ros.sensors_out import SensorOutputs
from vibro_ros.ros.sim_control import SimControl
from vibro_ros.ros.standard import SERVICE_QOS
from vibro_ros.ros.parameter_sets import ParameterSets
from vibro_ros.ros.rotor_input import RotorCommands
from vibro_ros.ros.stepping import Stepping, fault_text, warm_up

SHORTEST_TICK = 0.001     # [s] wall: pacing timer period limits (see pacing.tick_period)
LONGEST_TICK = 0.02
LATE_FRACTION = 0.5       # a publish later than this fraction of its wall period is late
LOG_THROTTLE = 2.0        # [s] wall between repeated warnings (rejected commands, watchdog)
TICK_BUDGET = 0.05        # [s] wall: longest a pacing tick works before the executor serves others
DIAGNOSTICS_TOPIC = "/diagnostics"   # absolute, where diagnostic_aggregator and rqt read


class VibroSim(ParameterSets, Node):
    """The sim node. ``scenario`` gives the parameter defaults (config/default.yaml when None);
    ROS parameter overrides win. With ``run_timer=False`` nothing steps by itself: call
    :meth:`advance` (in-process tests). ``ros_argv`` (the command line the context was made
    with) names the overrides of --params-file and -p, to refuse unknown names given for this
    node alone and warn once of those from shared wildcard sections (parameters.overrides_given).
    ``in_fleet``: a robot of a fleet (vibro_ros.ros.fleet: the fleet steps it and serves the
    standard services). Other keyword arguments go to :class:`Node`."""

    def __init__(self, *, scenario: Scenario | None = None, run_timer: bool = True,
                 ros_argv: list[str] | None = None, in_fleet: bool = False,
                 **node_kwargs) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        scenario = scenario or load_scenario(parameters.default_scenario_path())
        defaults_source = scenario.source
        defaults = parameters.scenario_defaults(scenario)
        # The namespace gives the default frame prefix; an override ('' included) wins.
        defaults["frame_prefix"] = defaults["frame_prefix"] or convert.namespace_prefix(
            self.get_namespace())
        # (the command line's overrides apply through the context: not where it is not used)
        argv = [*((ros_argv or []) if node_kwargs.get("use_global_arguments", True) else []),
                *(node_kwargs.get("cli_args") or [])]
        given, notes = parameters.overrides_given(self.get_fully_qualified_name(), argv,
                                                  node_kwargs.get("parameter_overrides"))
        ignored = parameters.declare(self, defaults, given)
        self._flat = parameters.current(self, defaults)
        scenario = parameters.check(self._flat, f"parameters of {self.get_fully_qualified_name()}")
        self.settings = settings = scenario.settings
        self.stepper = Stepper(scenario.params, period=1.0 / settings.physics_rate)
        warm_up(scenario.params, self.stepper.period)   # before the pacing starts
        self.geometry = rest_geometry(scenario.params)
        self.stats, self._throttle = RunStats(), Throttle(LOG_THROTTLE)
        self.paused = False
        self._finished: Future | None = None
        self._closed = False
        self.loop = Stepping(self.stepper, self.stats, settings.physics_rate, settings.publish_rate,
                             self._publish, self._log)
        self.loop.auto_reset = settings.auto_reset
        self.lease, self._expiring = ExcitationLease(settings.physics_rate), False

        # (diagnostics first: the recorder takes each channel's QoS from the node's publishers)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, QOS)
        frames = Frames(settings.frame_prefix, settings.odom_frame_id, settings.base_frame_id)
        self.sensors = SensorOutputs(self, scenario.sensors, scenario.params, settings.physics_rate,
                                     frames, self.stepper, self._diagnostics_pub)
        self.loop.sensors = self.sensors
        self.outputs = SimOutputs(self, robot_model(scenario.params), frames, self.stepper.state,
                                  publish_clock=settings.publish_clock, record=settings.record,
                                  ground=scenario.params.ground,
                                  rotor_states=not scenario.sensors.encoder.enabled)
        self.sensors.outputs = self.outputs
        self.odom_frame, self.base_frame = self.outputs.odom_frame, self.outputs.base_frame
        self.create_subscription(WrenchStamped, "wrench", self.wrench_callback, QOS, raw=True)
        self.rotors = RotorCommands(self)   # `commands`: rotor speeds (unbalanced exciter)
        self.create_service(Trigger, "~/reset", self.reset_callback, qos_profile=SERVICE_QOS)
        self.create_service(SetBool, "~/pause", self.pause_callback, qos_profile=SERVICE_QOS)
        self.control = SimControl(self, in_fleet)
        self.live = (LiveView(self, self.outputs, port=settings.foxglove_port,
                              host=settings.foxglove_host) if settings.foxglove_port else None)
        self._register_parameter_callbacks()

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
        for note in notes:
            log.warning(note)
        if ignored:
            log.warning(f"ignoring parameter(s) {ignored} from shared (wildcard) sections of "
                        "the params files: the sim does not declare them")
        if self.get_parameter("use_sim_time").value:
            log.warning("use_sim_time is true, but the sim is the clock source: "
                        "its pacing uses the wall clock regardless")
        log.info(f"defaults from {defaults_source} and the ROS parameters: physics "
                 f"{settings.physics_rate:g} Hz, publishing {settings.publish_rate:g} Hz, "
                 f"real-time factor {settings.real_time_factor:g}"
                 f"{' (as fast as possible)' if settings.real_time_factor == 0 else ''}, frames "
                 f"{self.odom_frame} -> {self.base_frame}"
                 + (f", recording to {settings.record}" if settings.record else "")
                 + (f", Foxglove on ws://{settings.foxglove_host}:{settings.foxglove_port}"
                    if settings.foxglove_port else ""))

    # ------------------------------------------------------------------ public API
    @property
    def sim_time(self) -> float:
        """Sim time [s] since the node started (keeps running across resets and failures)."""
        return self.loop.sim_time

    @property
    def sim_time_ns(self) -> int:
        return self.loop.stamp_ns()

    @property
    def fault(self) -> Outcome | None:
        """The model failure, if any (cleared by ~/reset)."""
        return self.loop.fault

    @property
    def distance(self) -> float:
        """Signed displacement along x [m] since the node started, summed over the runs
        between resets (negative for a robot that walked backward)."""
        return self.stats.distance + self.loop.last_state.x

    def advance(self, seconds: float) -> None:
        """Step ``seconds`` of sim time now, as fast as possible, publishing on the way."""
        self.loop.advance_to(self.stats.steps + round(seconds * self.settings.physics_rate))

    def stop_after(self, seconds: float) -> Future:
        """A future that completes once sim time reaches ``seconds`` (stepping stops there),
        or at a model failure without auto_reset (a scripted run ends there)."""
        self.loop.stop_step = round(seconds * self.settings.physics_rate)
        self.loop.on_stop = self._stopped
        self._finished = Future()
        if self.stats.steps >= self.loop.stop_step:
            self._finished.set_result(self.sim_time)
        return self._finished

    def _stopped(self) -> None:
        if self._finished is not None and not self._finished.done():
            self._finished.set_result(self.sim_time)
        if self._tick_timer is not None:
            self._tick_timer.cancel()  # nothing left to step (at factor 0 it would spin)

    def destroy_node(self) -> None:
        self.control.close()   # its action server (rclpy's destroy_node leaves waitables)
        super().destroy_node()

    def close(self) -> None:
        """Finish the recording (if any) and log a summary. Safe to call twice."""
        if self._closed:
            return
        self._closed = True
        if self.live is not None:
            self.live.close()
        self.outputs.close()
        wall, cpu = (time.monotonic() - self.stats.start_wall,
                     time.process_time() - self.stats.start_cpu)
        # Should the context be shut down already, /rosout is gone: log to the console only.
        logger = self.get_logger() if self.context.ok() else rclpy.logging.get_logger(
            f"{self.get_logger().name}.exit")
        logger.info(
            f"stopped at sim time {self.sim_time:.3f} s after {wall:.1f} s wall "
            f"({self.sim_time / wall if wall > 0 else 0.0:.2f}x real time, "
            f"CPU {100.0 * cpu / wall if wall > 0 else 0.0:.1f} %); "
            f"travelled {self.distance:.3f} m")

    # ------------------------------------------------------------------ stepping
    def _log(self, level: str, text: str) -> None:
        if level == "error":
            self.get_logger().error(text)
            if (self.loop.fault is not None and self._finished is not None
                    and not self._finished.done()):
                self._finished.set_result(self.sim_time)  # a scripted run ends (exit 1)
        elif self._throttle.ready(text[:40]):
            getattr(self.get_logger(), level)(text)

    def tick_callback(self) -> None:
        """Pacing timer: catch the physics up to the wall clock (or step a batch at factor 0),
        never working longer than TICK_BUDGET of wall time."""
        if self.paused:
            return
        loop, now = self.loop, time.monotonic()
        deadline = now + TICK_BUDGET
        if self.settings.real_time_factor == 0.0:
            # One publish period per tick: in between, commands and /clock's clients are served.
            loop.advance_to(loop.next_publish, deadline)
            return
        pacer, stats, rate = self._pacer, self.stats, self.settings.physics_rate
        target = pacer.target(now)
        dropped = pacer.drop_backlog(target, stats.steps, round(MAX_CATCH_UP * rate))
        if dropped:
            stats.dropped_time += dropped / rate
            self.get_logger().warning(
                f"physics fell {(target - stats.steps) / rate:.3f} s of sim time behind the "
                f"wall clock; dropping all but {MAX_CATCH_UP:g} s of it",
                throttle_duration_sec=LOG_THROTTLE)
            target -= dropped
        loop.advance_to(target, deadline)
        if target - stats.steps > 2 * self._steps_per_tick or stats.steps < target:
            stats.overruns += 1

    def _publish(self, state, stamp_ns: int) -> None:
        if self.lease.due(self.stats.steps):
            self._lease_expired()
        self.outputs.publish(state, stamp_ns)
        if self._tick_timer is not None and self._pacer is not None:
            late = time.monotonic() - self._pacer.due(self.stats.steps)
            self.stats.latency(late, self._late_after, self._diag_window)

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
                last = self.loop.publish_step(self.loop.publish_index - 1)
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
    def wrench_callback(self, data: bytes) -> None:
        """A wrench command (CDR): validate, then hold it until command_timeout of sim time."""
        self.stats.commands += 1
        msg, reason = convert.wrench_from_cdr(data)
        force = None
        if msg is not None:
            self.outputs.record("wrench", msg, self.sim_time_ns)
            force, reason = convert.wrench_to_force(msg, self.settings.max_force)
        if force is None:
            total = self.stats.reject(reason.partition(":")[0])
            if self._throttle.ready("rejected"):
                self.get_logger().warning(f"rejected wrench command ({total} rejected so "
                                          f"far): {reason}")
            return
        self.loop.hold(force, self.settings.command_timeout)

    def reset_callback(self, request: Trigger.Request,
                       response: Trigger.Response) -> Trigger.Response:
        """~/reset: the model back to rest (sim time keeps running; the command is dropped)."""
        cleared = self.loop.reset()
        self.stats.resets += 1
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
        self.control.world.pause_changed(self.paused)
        if was and not self.paused:
            self._retime()  # re-anchor the pacing on the wall clock
        response.success = True
        response.message = (f"{'paused' if self.paused else 'running'} at sim time "
                            f"{self.sim_time:.6f} s"
                            + ("" if was != self.paused else " (unchanged)"))
        return response

    def _lease_expired(self) -> None:
        """No commander renewed the excitation lease (ros/lease.py): the safe gait."""
        self.lease.expire(self.stats.steps)
        self._expiring = True
        try:
            self.set_parameters_atomically([Parameter(name, value=value) for name, value in
                                            {**SAFE_GAIT, LEASE_SETTING: 0.0}.items()])
        finally:
            self._expiring = False
        self.get_logger().warning(f"excitation lease ran out at sim time {self.sim_time:.3f} s "
                                  "(its commander stopped renewing it): generator off")

    def apply_parameters(self, scenario: Scenario, changes: list[Parameter]) -> None:
        """An accepted run-time change (ParameterSets): excitation now, settings from now on;
        a commander's set grants or renews the excitation lease."""
        old, self.settings = self.settings, scenario.settings
        if not self._expiring and grants({p.name for p in changes}):
            self.lease.granted(self.settings.excitation_lease, self.stats.steps)
        if any(p.name.startswith("sensors.") for p in changes):   # a set re-arms its fault
            self.sensors.set_sensors(scenario.sensors, self.stats.steps, [p.name for p in changes])
        if scenario.params.excitation != self.sensors.commanded_excitation:
            self.sensors.command_excitation(scenario.params.excitation)  # unless the rotor is stuck
        self.loop.auto_reset = self.settings.auto_reset
        if (old.real_time_factor, old.status_period) != (self.settings.real_time_factor,
                                                         self.settings.status_period):
            self._retime()

    # ------------------------------------------------------------------ reporting
    def condition(self) -> reports.Condition:
        fault = self.loop.fault
        return reports.Condition(sim_time=self.sim_time, distance=self.distance, paused=self.paused,
                                 fault=fault_text(fault) if fault else None,
                                 command_active=self.loop.command is not None,
                                 recording=self.outputs.recording_state(),
                                 lease=self.lease.state(self.stats.steps))

    def diagnostics_callback(self) -> None:
        """/diagnostics (wall time): achieved factor, overruns, late publishes, commands, modes."""
        if self.live is not None:   # wrenches the live view refused count as any refused one
            self.live.count_rejected(self.stats)
        now = self.stats.window(self.distance)
        status = reports.diagnostic_status(
            self.stats, self._diag_window, now, self.settings, self.condition(),
            name=f"{self.get_fully_qualified_name()}: simulation",
            hardware_id=f"vibro_ros sim {self.get_namespace()}")
        msg = DiagnosticArray(status=[status, self.sensors.status(self.stats.steps)])
        convert.to_stamp(self.sim_time_ns, msg.header.stamp)
        self._diagnostics_pub.publish(msg)
        self.outputs.record(DIAGNOSTICS_TOPIC, msg, self.sim_time_ns)
        self._diag_window = now

    def status_callback(self) -> None:
        """The one-line status log: sim time, travel, average speed, mode shares, real-time factor."""
        now = self.stats.window(self.distance)
        self.get_logger().info(reports.status_line(self._status_window, now, self.settings,
                                                   self.condition()))
        self._status_window = now


def main(argv: list[str] | None = None) -> int:
    """The ``sim`` executable (``python -m vibro_ros.ros.sim_node``): see
    :func:`vibro_ros.ros.sim_main.main`, where it lives (imported here on call: it builds
    this module's node)."""
    from vibro_ros.ros.sim_main import main as sim_main

    return sim_main(argv)


if __name__ == "__main__":
    sys.exit(main())
