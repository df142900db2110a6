"""The ``vibro_sim`` node: the suspension model as a virtual ROS 2 device (``ros2 run vibro_ros sim``).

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
import signal
import sys
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt8
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from vibro_ros.config import NODE_NAME, Scenario, load_scenario
from vibro_ros.exceptions import ConfigError, RecordingError, SimulationError, VibroError
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper
from vibro_ros.recording.cdr import CdrEncoders
from vibro_ros.ros import convert, parameters
from vibro_ros.ros.pacing import (MAX_CATCH_UP, Pacer, RunStats, quantile, shares,
                                  tick_period)

try:  # only a full ROS install has tf2_msgs; the wheels used by the tests do not
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the installation
    TFMessage = None

SHORTEST_TICK = 0.001     # [s] wall: pacing timer period limits (see pacing.tick_period)
LONGEST_TICK = 0.02
LATE_FRACTION = 0.5       # a publish later than this fraction of its wall period is late
LOG_THROTTLE = 2.0        # [s] wall between repeated warnings (rejected commands, watchdog)
RTF_WARN_FRACTION = 0.05  # diagnostics warn when the achieved factor is off by more
MODE_LABELS = {Mode.STICK: "stick", Mode.SLIP_FORWARD: "slip+", Mode.SLIP_BACKWARD: "slip-",
               Mode.FLIGHT: "flight"}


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

    def __init__(self, *, scenario: Scenario | None = None, run_timer: bool = True, **node_kwargs) -> None:
        super().__init__(NODE_NAME, **node_kwargs)
        scenario = scenario or load_scenario(default_scenario_path())
        defaults_source = scenario.source
        defaults = parameters.scenario_defaults(scenario)
        parameters.declare(self, defaults, self._parameter_overrides)
        self._flat = parameters.current(self, defaults)
        scenario = parameters.check(self._flat, source=f"parameters of {self.get_fully_qualified_name()}")
        self.settings = settings = scenario.settings
        self.stepper = Stepper(scenario.params, period=1.0 / settings.physics_rate)
        self.geometry = rest_geometry(scenario.params)
        self.stats = RunStats()
        self.paused = False
        self.fault: str | None = None      # set when the model fails; cleared by ~/reset
        self._ns_per_step = 1e9 / settings.physics_rate
        self._publish_index = 1            # publish instants are 1/publish_rate apart, from t = 0
        self._next_publish = self._publish_step(1)
        self._command: tuple[float, float] | None = None
        self._command_expiry = 0
        self._stop_step: int | None = None
        self._finished: Future | None = None
        self._recorder = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.odom_frame, self.base_frame = convert.frame_names(self.get_namespace())

        qos = QoSProfile(depth=10)
        self._pubs = {
            "odom": self.create_publisher(Odometry, "odom", qos),
            "contact": self.create_publisher(WrenchStamped, "contact", qos),
            "friction_state": self.create_publisher(JointState, "friction_state", qos),
            "contact_mode": self.create_publisher(UInt8, "contact_mode", qos),
            "robot_markers": self.create_publisher(MarkerArray, "robot_markers", qos),
        }
        if settings.publish_clock:
            self._pubs["/clock"] = self.create_publisher(ClockMsg, "/clock", qos)
        if TFMessage is not None:
            self._pubs["/tf"] = self.create_publisher(TFMessage, "/tf", QoSProfile(depth=100))
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, "diagnostics", qos)
        self._msgs = self._new_messages()
        self._encoders = self._new_encoders()
        self.create_subscription(WrenchStamped, "wrench", self.wrench_callback, qos)
        self.create_service(Trigger, "~/reset", self.reset_callback)
        self.create_service(SetBool, "~/pause", self.pause_callback)
        self.add_pre_set_parameters_callback(self.coerce_callback)
        self.add_on_set_parameters_callback(self.parameters_callback)
        self.add_post_set_parameters_callback(self.parameters_applied_callback)

        self._diag_window = self.stats.window(0.0)
        self._status_window = self.stats.window(0.0)
        self._tick_timer = None
        self._status_timer = None
        self._run_timer = run_timer
        self._pacer: Pacer | None = None
        self._steps_per_tick = 0.0
        self._late_after = 0.0
        self.create_timer(1.0 / settings.diagnostics_rate, self.diagnostics_callback, clock=self._steady)
        self._retime()
        self._open_recorder()
        if self.get_parameter("use_sim_time").value:
            self.get_logger().warning("use_sim_time is true, but the sim is the clock source: "
                                      "its pacing uses the wall clock regardless")
        self.get_logger().info(
            f"defaults from {defaults_source}, overridden by ROS parameters: physics {settings.physics_rate:g} Hz, publishing "
            f"{settings.publish_rate:g} Hz, real-time factor {settings.real_time_factor:g}"
            f"{' (as fast as possible)' if settings.real_time_factor == 0 else ''}, "
            f"frames {self.odom_frame} -> {self.base_frame}")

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
        if self._recorder is not None:
            recorder, self._recorder = self._recorder, None
            try:
                recorder.close()
            except RecordingError as exc:
                self.get_logger().error(f"recording could not be finished: {exc}")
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
        stamp = round(self.stats.steps * self._ns_per_step)
        m, geo = self._msgs, self.geometry
        out = {
            "odom": convert.odometry(state, stamp, geo, m["odom"], self.odom_frame, self.base_frame),
            "contact": convert.contact(state, stamp, m["contact"], self.odom_frame),
            "friction_state": convert.friction_state(state, stamp, m["friction_state"]),
            "contact_mode": convert.contact_mode(state, m["contact_mode"]),
            "robot_markers": convert.markers(state, stamp, geo, m["robot_markers"], self.odom_frame),
        }
        if "/clock" in m:
            out["/clock"] = convert.clock(stamp, m["/clock"])
        if "/tf" in m:
            convert.transform(state, stamp, geo, m["/tf"].transforms[0], self.odom_frame, self.base_frame)
            out["/tf"] = m["/tf"]
        if self._recorder is None:
            encoders = self._encoders
            for topic, msg in out.items():
                self._pubs[topic].publish(encoders[topic](msg) if encoders else msg)
        else:
            self._publish_recorded(stamp, out)
        if self._tick_timer is not None and self._pacer is not None:
            late = time.monotonic() - self._pacer.due(self.stats.steps)
            self.stats.latency(late, self._late_after, self._diag_window)
        self._publish_index += 1
        self._next_publish = self._publish_step(self._publish_index)

    def _publish_step(self, index: int) -> int:
        """Step count of publish instant ``index`` (the first step at or after index/publish_rate)."""
        return math.ceil(index * self.settings.physics_rate / self.settings.publish_rate - 1e-9)

    def _new_messages(self) -> dict:
        state, geo, stamp = self.stepper.state, self.geometry, 0
        m = {
            "odom": convert.odometry(state, stamp, geo),
            "contact": convert.contact(state, stamp),
            "friction_state": convert.friction_state(state, stamp),
            "contact_mode": convert.contact_mode(state),
            "robot_markers": convert.markers(state, stamp, geo),
        }
        if "/clock" in self._pubs:
            m["/clock"] = convert.clock(stamp)
        if "/tf" in self._pubs:
            m["/tf"] = TFMessage(transforms=[convert.transform(state, stamp, geo)])
        return m

    def _new_encoders(self) -> dict:
        """CDR encoders of the published messages: publishing their bytes costs a fraction
        of rclpy's conversion of a message object (docs/performance.md). Empty, so that
        message objects are published, where a message definition cannot be found."""
        try:
            cdr = CdrEncoders()
            return {topic: cdr.encoder(type(msg), rclpy=True) for topic, msg in self._msgs.items()}
        except RecordingError as exc:
            self.get_logger().warning(f"publishing message objects (no CDR encoder: {exc})")
            return {}

    def _retime(self) -> None:
        """(Re)start the pacing and status timers for the current settings."""
        s = self.settings
        if self._tick_timer is not None:
            self.destroy_timer(self._tick_timer)
            self._tick_timer = None
        if self._run_timer:
            if s.real_time_factor > 0.0:
                period = tick_period(s.publish_rate, s.real_time_factor, SHORTEST_TICK, LONGEST_TICK)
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
        self._record("wrench", msg)
        force, reason = convert.wrench_to_force(msg, self.settings.max_force)
        if force is None:
            total = self.stats.reject(reason.partition(":")[0])
            self.get_logger().warning(f"rejected wrench command ({total} rejected so far): {reason}",
                                      throttle_duration_sec=LOG_THROTTLE)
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

    def reset_callback(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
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

    def pause_callback(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        """~/pause: true stops stepping (sim time and /clock stand still), false resumes."""
        was = self.paused
        self.paused = bool(request.data)
        if was and not self.paused:
            self._retime()  # re-anchor the pacing on the wall clock
        response.success = True
        response.message = (f"{'paused' if self.paused else 'running'} at sim time "
                            f"{self.sim_time:.6f} s" + ("" if was != self.paused else " (unchanged)"))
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
            self._flat[p.name] = float(p.value) if isinstance(self._flat[p.name], float) else p.value
        scenario = parameters.check(self._flat)
        old, self.settings = self.settings, scenario.settings
        if scenario.params.excitation != self.stepper.params.excitation:
            self.stepper.set_excitation(scenario.params.excitation)
        if (old.real_time_factor, old.status_period) != (self.settings.real_time_factor,
                                                         self.settings.status_period):
            self._retime()
        self.get_logger().info("parameters changed: " + ", ".join(f"{p.name}={p.value!r}" for p in changes))

    # ------------------------------------------------------------------ reporting
    def diagnostics_callback(self) -> None:
        """diagnostics (wall-time rate): achieved factor, overruns, late publishes, commands, modes."""
        stats, w = self.stats, self._diag_window
        now = stats.window(self.distance)
        wall = max(now.wall - w.wall, 1e-9)
        achieved = (now.steps - w.steps) / self.settings.physics_rate / wall
        mode_share = shares(now.modes, w.modes)
        target = self.settings.real_time_factor
        problems = [f"model failure: {self.fault}"] if self.fault else []
        if stats.overruns:
            problems.append(f"{stats.overruns} step overruns")
        if stats.rejected_total:
            problems.append(f"{stats.rejected_total} commands rejected")
        if not (self.paused or self.fault) and target > 0 and abs(achieved - target) > RTF_WARN_FRACTION * target:
            problems.append(f"real-time factor {achieved:.3f} instead of {target:g}")
        status = DiagnosticStatus(
            level=(DiagnosticStatus.ERROR if self.fault else
                   DiagnosticStatus.WARN if problems else DiagnosticStatus.OK),
            name=f"{self.get_fully_qualified_name()}: simulation",
            hardware_id=f"vibro_ros sim {self.get_namespace()}",
            message="; ".join(problems) or ("paused" if self.paused else "running"))
        values = {
            "sim_time": f"{self.sim_time:.6f}", "steps": stats.steps,
            "wall_time": f"{now.wall - stats.start_wall:.6f}",
            "cpu_time": f"{now.cpu - stats.start_cpu:.6f}",
            "physics_rate": self.settings.physics_rate, "paused": self.paused,
            "real_time_factor_target": target, "real_time_factor": f"{achieved:.4f}",
            "real_time_factor_total": f"{self.sim_time / max(now.wall - stats.start_wall, 1e-9):.4f}",
            "cpu_percent": f"{100.0 * (now.cpu - w.cpu) / wall:.2f}",
            "step_overruns": stats.overruns, "dropped_time": f"{stats.dropped_time:.6f}",
            "publishes": stats.publishes, "late_publishes": stats.late_publishes,
            "publish_latency_p99_ms": f"{1e3 * quantile(w.latencies, 0.99):.3f}",
            "publish_latency_max_ms": f"{1e3 * max(w.latencies, default=0.0):.3f}",
            "commands_received": stats.commands, "commands_rejected": stats.rejected_total,
            **{f"rejected_{k.replace('-', '_').replace(' ', '_')}": v for k, v in stats.rejected.items()},
            "parameter_sets_refused": stats.refused_parameters,
            "watchdog_timeouts": stats.watchdog_timeouts, "command_active": self._command is not None,
            "fault": self.fault or "", "resets": stats.resets, "distance": f"{self.distance:.6f}",
            **{f"mode_share_{m.name.lower()}": f"{share:.4f}" for m, share in zip(Mode, mode_share)},
        }
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        convert.to_stamp(self.sim_time_ns, msg.header.stamp)
        self._diagnostics_pub.publish(msg)
        self._record("diagnostics", msg)
        self._diag_window = now

    def status_callback(self) -> None:
        """The one-line status log: sim time, travel, mean speed, mode shares, real-time factor."""
        w, now = self._status_window, self.stats.window(self.distance)
        wall = max(now.wall - w.wall, 1e-9)
        achieved = (now.steps - w.steps) / self.settings.physics_rate / wall
        mode_share = shares(now.modes, w.modes)
        speed = self.distance / self.sim_time if self.sim_time > 0 else 0.0
        modes = " ".join(f"{MODE_LABELS[m]} {100 * s:.0f}%" for m, s in zip(Mode, mode_share))
        self.get_logger().info(
            f"sim {self.sim_time:8.2f} s | travelled {self.distance:7.3f} m, mean {speed:.3f} m/s | "
            f"{modes} | RTF {achieved:.2f}{' (paused)' if self.paused else ''}")
        self._status_window = now

    def _publish_recorded(self, stamp: int, out: dict) -> None:
        """Publish the CDR bytes the recorder encodes, and record the same bytes."""
        try:
            encoded = {topic: self._recorder.encode(topic, msg) for topic, msg in out.items()}
            for topic, data in encoded.items():
                self._pubs[topic].publish(data)
            self._recorder.write_encoded(stamp, encoded)
        except RecordingError as exc:
            self.get_logger().error(f"recording stopped: {exc}")
            recorder, self._recorder = self._recorder, None
            try:
                recorder.close()
            except RecordingError:
                pass
            for topic, msg in out.items():
                self._pubs[topic].publish(msg)

    def _record(self, topic: str, msg) -> None:
        """Record one message (a received command, diagnostics) at the current sim time."""
        if self._recorder is not None:
            try:
                self._recorder.record(topic, msg, self.sim_time_ns)
            except RecordingError as exc:
                self.get_logger().error(f"recording stopped: {exc}")
                self._recorder = None

    def _open_recorder(self) -> None:
        if not self.settings.record:
            return
        try:
            from vibro_ros.recording.recorder import open_sim_recorder
        except ImportError as exc:
            raise ConfigError(f"record = {self.settings.record!r}: in-process recording is not "
                              f"available ({exc})") from exc
        self._recorder = open_sim_recorder(self.settings.record, self)
        self.get_logger().info(f"recording to {self.settings.record}")


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def main(argv: list[str] | None = None) -> int:
    """``sim [--duration SEC] [--real-time-factor F] [--ros-args ...]``; exit status 0 on Ctrl-C."""
    argv = list(sys.argv if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="sim",
        description="vibro_ros virtual device: steps the suspension model in real time and "
                    "publishes odom, contact, friction_state, contact_mode, robot_markers, "
                    "diagnostics and /clock; subscribes wrench.",
        epilog="ROS arguments follow --ros-args, e.g. --ros-args --params-file "
               "config/default.yaml -p excitation.x.amplitude:=0.0 -r __ns:=/robot1")
    parser.add_argument("--duration", type=float, default=None, metavar="SEC",
                        help="stop after this much sim time (default: run until Ctrl-C)")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="F",
                        help="override the real_time_factor parameter (0 = as fast as possible)")
    args = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    if args.duration is not None and not args.duration >= 0:
        parser.error(f"--duration must be >= 0, got {args.duration}")
    # SIGTERM ends the run like Ctrl-C, also before rclpy.init installs its own handler
    # (which shuts the context down and then calls this one).
    signal.signal(signal.SIGTERM, _interrupt)
    overrides = []
    if args.real_time_factor is not None:
        overrides.append(Parameter("real_time_factor", value=float(args.real_time_factor)))
    node = None
    try:
        rclpy.init(args=argv)
        node = VibroSim(parameter_overrides=overrides)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        if args.duration is None:
            executor.spin()
        else:
            executor.spin_until_future_complete(node.stop_after(args.duration))
            if node.fault is not None:
                return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except VibroError as exc:  # a bad parameter or scenario, an unusable record path
        print(f"sim: {exc}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
