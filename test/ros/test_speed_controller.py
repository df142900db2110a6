"""The speed controller node: cmd_vel in, the sim's excitation parameters out, closed on odom.

The speed controller's acceptance runs in the in-process harness (lockstep, as fast as possible, the
controller on sim time), the command line and a run of the executable against the sim in
another process (real-time factor 2), in a namespace.
"""

from __future__ import annotations

import contextlib
import math
import re
import signal
import subprocess
import sys
import threading
import time
import types
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Twist
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from vibro_ros.config import load_scenario
from vibro_ros.control import Planner
from vibro_ros.control.twin import REST
from vibro_ros.ros import speed_controller as speed_controller_module
from vibro_ros.ros.speed_controller import SpeedController, compute_speed_map
from vibro_ros.ros.speed_report import command_error

STEPS = (0.0, 0.10, 0.20, 0.05, 0.0)   # [m/s] the issue's target profile
TOLERANCE = 0.10                       # +-10 % of the target (the acceptance band)
# For a target of 0 "+-10 %" is read as 10 % of the smallest non-zero target.
ZERO_TOLERANCE = TOLERANCE * min(v for v in STEPS if v > 0)
SETTLE = 3.0                           # [s] within this of a step the mean is on target
SETTLE_OFF = 5.0                       # [s] the same with the sim's friction 20 % off the map's
SEGMENT = 5.0                          # [s] sim time per step
COMMAND_PERIOD = 0.1                   # [s] sim time between cmd_vel messages


@pytest.fixture(scope="session")
def speed_map(config_dir):
    """The default scenario's speed map as the node computes it at start, once a session."""
    return compute_speed_map(load_scenario(config_dir / "default.yaml"))


@pytest.fixture
def map_csv(speed_map, tmp_path):
    """The map as a file, as ``vibro-sweep`` writes it."""
    path = tmp_path / "speed_map.csv"
    speed_map.save(path)
    return path


class Teleop(Node):
    """Publishes ``speed`` on cmd_vel every COMMAND_PERIOD of sim time (None: silent) and
    keeps the controller's diagnostics."""

    def __init__(self, **kwargs) -> None:
        super().__init__("teleop", **kwargs)
        self.speed: float | None = None
        self.twist = Twist()
        self.pub = self.create_publisher(Twist, "cmd_vel", QoSProfile(depth=10))
        self.status: DiagnosticStatus | None = None
        self.feet: list[tuple[float, float]] = []    # (t [s], feet position [m])
        self.create_subscription(JointState, "friction_state", self.feet_callback,
                                 QoSProfile(depth=10))
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics_callback,
                                 QoSProfile(depth=10))
        self.create_timer(COMMAND_PERIOD, self.tick)

    def tick(self) -> None:
        if self.speed is not None:
            self.twist.linear.x = float(self.speed)
            self.pub.publish(self.twist)

    def feet_callback(self, msg: JointState) -> None:
        self.feet.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec,
                          msg.position[0]))

    def feet_speed(self, window: float) -> float:
        """Mean speed of the feet over the last ``window`` [s] of sim time [m/s]."""
        t1, x1 = self.feet[-1]
        t0, x0 = next((t, x) for t, x in reversed(self.feet) if t <= t1 - window + 1e-9)
        return (x1 - x0) / (t1 - t0)

    def feet_stuck(self, window: float) -> bool:
        """The feet did not move over the last ``window`` [s] (at least 10 samples in it:
        a subscriber of a sim in another process may miss some)."""
        t1 = self.feet[-1][0]
        recent = [x for t, x in self.feet if t >= t1 - window]
        return len(recent) >= 10 and max(recent) == min(recent)

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith(": speed control"):
                self.status = status

    def values(self) -> dict[str, str]:
        return {kv.key: kv.value for kv in self.status.values} if self.status else {}


def controlled(harness, speed_map, **params):
    """A controller (``speed_map``: a SpeedMap, or the path of a CSV for its ``speed_map``
    parameter) and a teleop node in ``harness``'s loop, in the sim's namespace."""
    if isinstance(speed_map, Path):
        speed_map, params = None, {**params, "speed_map": str(speed_map)}
    controller = harness.add_node(SpeedController(speed_map=speed_map,
                                                  **harness.node_options(**params)))
    teleop = harness.add_node(Teleop(**harness.node_options()))
    return controller, teleop


def step_means(sim, teleop, steps, segment, settle) -> list[tuple[float, float]]:
    """(target, mean speed from ``settle`` after the step to the next step) per step: of the
    body (odom), and for a target of 0 of the feet: a stopped robot's body keeps swaying on
    its lightly damped legs (+-5 mm at 1.5 Hz) while the feet stick."""
    rows = []
    for target in steps:
        teleop.speed = target
        sim.advance(segment)
        window = segment - settle
        rows.append((target, sim.mean_speed(window) if target else teleop.feet_speed(window)))
    return rows


def off_target(rows) -> list[tuple[float, float]]:
    return [(target, mean) for target, mean in rows
            if abs(mean - target) > max(TOLERANCE * target, ZERO_TOLERANCE if target == 0 else 0)]


def test_only_forward_finite_commands_are_followed():
    assert command_error(Twist()) == ""
    twist = Twist()
    twist.linear.x = 0.1
    assert command_error(twist) == ""
    twist.angular.z = 0.5
    assert "angular.z = 0.5" in command_error(twist)
    twist.angular.z, twist.linear.x = 0.0, math.nan
    assert "not finite" in command_error(twist)


def test_the_planner_map_reaches_the_issue_targets(speed_map):
    v_min, v_max = Planner(speed_map).reachable
    assert v_max > max(STEPS) and v_min <= 0.0


@pytest.mark.vibro_sim(namespace="/robot1")
def test_tracks_the_target_steps(vibro_sim, speed_map):
    controller, teleop = controlled(vibro_sim, speed_map)
    rows = step_means(vibro_sim, teleop, STEPS, SEGMENT, SETTLE)
    assert not off_target(rows), rows
    assert vibro_sim.never_failed, vibro_sim.failures
    # diagnostics come on wall time: wait for one from after the last step
    assert vibro_sim.spin_until(lambda: teleop.values().get("target_speed") == "0.000000")
    values = teleop.values()
    assert teleop.status.name == "/robot1/speed_controller: speed control"
    assert values["saturated"] == "False" and values["excitation.x.amplitude"] == "0"
    assert int(values["commands_received"]) > 0 and values["commands_refused"] == "0"
    assert controller.counters.parameter_sets_refused == 0


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_tracks_with_the_friction_20_percent_off_the_map(vibro_sim_factory, speed_map,
                                                          default_params, factor):
    sim = vibro_sim_factory(params={"mu_s": default_params.mu_s * factor,
                                    "mu_k": default_params.mu_k * factor})
    _, teleop = controlled(sim, speed_map)
    rows = step_means(sim, teleop, (0.10, 0.20, 0.05), SETTLE_OFF + 2.0, SETTLE_OFF)
    assert not off_target(rows), rows
    assert sim.never_failed, sim.failures


def test_command_timeout_stops_the_robot(vibro_sim, map_csv):
    controller, teleop = controlled(vibro_sim, map_csv, command_timeout=0.5)
    assert controller.speed_map.source == "loaded: speed_map.csv"
    teleop.speed = 0.1
    vibro_sim.advance(3.0)
    assert vibro_sim.mean_speed(window=1.0) > 0.05
    teleop.speed = None              # the teleop goes silent
    vibro_sim.advance(0.6)
    assert controller.counters.command_timeouts == 1 and controller.target == 0.0
    vibro_sim.advance(1.5)
    assert teleop.feet_stuck(window=1.0)
    node = vibro_sim.node
    assert node.get_parameter("excitation.x.amplitude").value == 0.0
    assert node.get_parameter("excitation.y.amplitude").value == 0.0
    assert vibro_sim.never_failed


def test_a_cmd_vel_before_the_first_clock_does_not_time_out_when_the_clock_comes(
        ros_context, speed_map):
    """A cmd_vel taken at sim time 0 (no /clock yet) counted a command timeout the moment
    the clock came (the bench saw one extra timeout in 8 of 10 runs)."""
    controller = SpeedController(speed_map=speed_map, context=ros_context,
                                 parameter_overrides=[Parameter("use_sim_time", value=True)])
    try:
        assert controller.get_clock().now().nanoseconds == 0      # no /clock yet
        forward = Twist()
        forward.linear.x = 0.1
        controller.cmd_vel_callback(forward)
        clock = controller.get_clock()
        clock.set_ros_time_override(Time(seconds=5.0, clock_type=clock.clock_type))
        controller.watchdog_callback()
        assert controller.counters.command_timeouts == 0 and controller.target == 0.1
        clock.set_ros_time_override(Time(seconds=5.6, clock_type=clock.clock_type))
        controller.watchdog_callback()                              # 0.6 s after: it times out
        assert controller.counters.command_timeouts == 1 and controller.target == 0.0
    finally:
        controller.destroy_node()


def test_an_integer_for_a_float_setting_is_taken_as_that_float(ros_context, speed_map):
    """``-p command_timeout:=1`` stopped the controller at start (INTEGER for a DOUBLE), and
    ``ros2 param set`` of an integer was refused."""
    controller = SpeedController(speed_map=speed_map, context=ros_context, parameter_overrides=[
        Parameter("command_timeout", value=1), Parameter("rotor_command_rate", value=10)])
    try:
        assert controller.get_parameter("command_timeout").value == 1.0
        assert controller.get_parameter("rotor_command_rate").value == 10.0
        assert isinstance(controller.get_parameter("command_timeout").value, float)
        # and at run time, as `ros2 param set /speed_controller command_timeout 2`
        assert controller.set_parameters([Parameter("command_timeout", value=2)])[0].successful
        assert controller.get_parameter("command_timeout").value == 2.0
    finally:
        controller.destroy_node()


def test_tracks_again_after_a_reset_of_the_sim(vibro_sim, speed_map):
    # ~/reset puts the robot at rest and restarts the odom origin at 0 (sim time runs on)
    controller, teleop = controlled(vibro_sim, speed_map)
    teleop.speed = 0.1
    vibro_sim.advance(4.0)
    vibro_sim.node.reset_callback(Trigger.Request(), Trigger.Response())
    vibro_sim.advance(SETTLE + 2.0)
    assert abs(vibro_sim.mean_speed(window=2.0) - 0.1) <= TOLERANCE * 0.1
    assert not controller.plan.saturated


def test_refused_commands_leave_the_target(vibro_sim, speed_map):
    controller, teleop = controlled(vibro_sim, speed_map)
    teleop.speed = 0.1
    vibro_sim.advance(0.5)
    teleop.twist.angular.z = 1.0     # a turn: this robot cannot
    vibro_sim.advance(0.3)
    assert controller.counters.commands_refused >= 2 and controller.target == 0.1
    vibro_sim.advance(0.5)           # the last good command timed out meanwhile
    assert controller.target == 0.0 and controller.counters.command_timeouts == 1


def test_a_sim_that_refuses_the_excitation_is_not_pressed(vibro_sim, speed_map):
    # Pointed at itself, the controller sets parameters a node without a generator refuses.
    controller, teleop = controlled(vibro_sim, speed_map, sim="speed_controller")
    teleop.speed = 0.1
    vibro_sim.advance(2.0)
    assert controller.counters.parameter_sets_refused >= 1
    assert controller.counters.parameter_sets == controller.counters.parameter_sets_refused
    assert vibro_sim.spin_until(lambda: teleop.status is not None
                                and teleop.status.level == DiagnosticStatus.WARN)
    assert "refused" in teleop.status.message


def test_waits_for_a_sim_that_is_not_there(vibro_sim, speed_map):
    controller, teleop = controlled(vibro_sim, speed_map, sim="no_such_sim")
    teleop.speed = 0.1
    vibro_sim.advance(1.0)
    assert controller.counters.parameter_sets == 0 and controller.target == 0.1
    assert vibro_sim.spin_until(lambda: teleop.status is not None)
    assert teleop.status.level == DiagnosticStatus.WARN
    assert "waiting for the sim" in teleop.status.message
    assert teleop.values()["sim_ready"] == "False"


def controller_command(*ros_args: str) -> list[str]:
    return [sys.executable, "-m", "vibro_ros.ros.speed_controller", "--ros-args", *ros_args]


def stops_at_the_command_timeout(sim, teleop) -> None:
    """cmd_vel falls silent: the robot stops after the command timeout, counted once."""
    teleop.speed = None
    sim.advance(3.0)
    assert teleop.feet_stuck(window=1.0)
    assert int(teleop.values()["command_timeouts"]) == 1


@contextlib.contextmanager
def controller_process(sim, ros_env, *ros_args: str):
    """The controller executable in /robot1 on sim time (diagnostics at 10 Hz, ``ros_args``
    added) and a Teleop in ``sim``, yielded as ``run.teleop`` once the controller is ready
    (its map is in) and sees the sim; then ended with SIGINT (killed after 30 s), its
    Popen and output in ``run.process`` and ``run.out``."""
    process = subprocess.Popen(
        controller_command("-p", "use_sim_time:=true", "-p", "diagnostics_rate:=10.0",
                           *ros_args, "-r", "__ns:=/robot1"),
        env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    run = types.SimpleNamespace(process=process, teleop=None, out="")
    try:
        run.teleop = sim.add_node(Teleop(**sim.node_options()))
        assert sim.wait_matched(run.teleop.pub, timeout=60.0)
        # ready: the map is in; sim_ready: the sim takes the controller's output (either first)
        assert sim.spin_until(lambda: run.teleop.values().get("ready") == "True"
                              and run.teleop.values().get("sim_ready") == "True", 60.0)
        yield run
    finally:
        process.send_signal(signal.SIGINT)
        try:
            run.out, _ = process.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            run.out, _ = process.communicate()


# Factor 2: the three processes keep up with the sim's 100 Hz topics on a loaded CI box. At
# factor 0 a subscriber in another process falls behind by its own processing time (its
# queues keep the newest messages): as fast as possible is the lockstep harness's, above.
@pytest.mark.vibro_sim(namespace="/robot1", real_time_factor=2.0)
def test_drives_a_sim_process_in_a_namespace(vibro_sim_process, ros_env):
    # (the controller holds the robot and computes its speed map at start)
    sim = vibro_sim_process
    with controller_process(sim, ros_env) as run:
        teleop = run.teleop
        teleop.speed = 0.1
        sim.advance(6.0)
        assert abs(sim.mean_speed(window=2.0) - 0.1) <= TOLERANCE * 0.1
        stops_at_the_command_timeout(sim, teleop)
    process, out = run.process, run.out
    assert process.returncode == 0, out
    assert re.search(r"speed map computed: \d+ gaits x [\d.]+ s in [\d.]+ s", out), out
    assert "cmd_vel (0 refused)" in out and "Traceback" not in out


@pytest.mark.parametrize("setting, named", [
    ("speed_map:={tmp}/none.csv", "none.csv"),
    ("scenario:={tmp}/none.yaml", "none.yaml"),
    ("sim:=bad name", "sim"),
    ("command_timeout:=-1.0", "command_timeout"),
])
def test_bad_settings_stop_at_start(ros_env, tmp_path, setting, named):
    done = subprocess.run(controller_command("-p", setting.format(tmp=tmp_path)),
                          env=ros_env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stderr.startswith("speed_controller: ") and named in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


HELD_WALL_LIMIT = 30.0   # [s] wall: the slow map waits this long for the test at most


def test_holds_the_robot_before_it_computes_its_map(vibro_sim_process, speed_map, monkeypatch):
    # The sim walks on its own generator (real time, another process). A controller that has
    # to compute its map must stop the robot first, not seconds later once the map is in.
    sim = vibro_sim_process
    released = threading.Event()

    def slow_map(scenario):   # the computation, held until the test has looked
        released.wait(HELD_WALL_LIMIT)
        return speed_map

    monkeypatch.setattr(speed_controller_module, "compute_speed_map", slow_map)
    controller = sim.add_node(SpeedController(**sim.node_options()))
    teleop = sim.add_node(Teleop(**sim.node_options()))
    teleop.speed = 0.1                       # a command while not ready is kept, not followed
    assert sim.run_until(lambda: teleop.feet_stuck(window=1.0), timeout_sim=10.0)
    assert not released.is_set() and not controller.ready, "held only after the map was in"
    assert sim.spin_until(lambda: teleop.values().get("ready") == "False")
    assert "not ready" in teleop.status.message
    assert teleop.values()["map_source"] == "computing"
    assert controller.plan.gait.is_stop and controller.counters.commands > 0
    released.set()
    assert sim.spin_until(lambda: controller.ready)
    x_ready = sim.odom.x
    assert sim.run_until(lambda: sim.odom.x - x_ready > 0.1, timeout_sim=10.0), \
        "the command received while the map was computed is followed once it is in"
    assert sim.never_failed


def test_a_computed_map_that_cannot_drive_keeps_the_robot_stopped(vibro_sim, monkeypatch):
    def no_map(scenario):
        raise ValueError("no gait of the map walks")

    monkeypatch.setattr(speed_controller_module, "compute_speed_map", no_map)
    controller = vibro_sim.add_node(SpeedController(**vibro_sim.node_options()))
    assert vibro_sim.spin_until(lambda: controller.failure is not None)
    assert "no gait of the map walks" in controller.failure and not controller.ready
    vibro_sim.advance(0.5)
    assert vibro_sim.node.get_parameter("excitation.x.amplitude").value == 0.0
    assert controller.snapshot().failure == controller.failure


# ---------------------------------------------------------------- the unbalanced exciter
UNBALANCED = Path(__file__).resolve().parents[2] / "config" / "unbalanced.yaml"
ROTOR_TARGET = 0.15      # [m/s] above the knee of the device's speed over rotor speed
ROTOR_SETTLE = 5.0       # [s] the loop's settle limit off the map (control/schedule.SETTLE_OFF)
TWIN_TARGET = 0.05       # [m/s] a step down into the fold: the rotor loop asks its twin


@pytest.fixture(scope="session")
def rotor_map():
    return compute_speed_map(load_scenario(UNBALANCED))


@pytest.mark.vibro_sim(scenario=UNBALANCED, namespace="/robot1")
def test_drives_the_rotors_of_an_unbalanced_sim(vibro_sim, rotor_map):
    # the sim's start command (30 rad/s in config/unbalanced.yaml) would walk the robot: the
    # controller commands 0 from its start, before any cmd_vel
    sim = vibro_sim
    controller, teleop = controlled(sim, rotor_map)
    assert controller.rotor_output is not None
    assert controller.rotor_output.topic == "/robot1/commands"
    sim.advance(3.0)
    assert abs(sim.odom.x) < 0.01 and teleop.feet_stuck(window=1.0)
    assert sim.node.stepper.rotor_command == (0.0, 0.0)
    teleop.speed = ROTOR_TARGET
    sim.advance(ROTOR_SETTLE + 3.0)
    assert abs(sim.mean_speed(window=3.0) - ROTOR_TARGET) <= TOLERANCE * ROTOR_TARGET
    assert 20.0 < sim.node.stepper.rotor_command[0] < rotor_map.rotors.max_speed
    # a direction the exciter cannot walk: refused with the reason, rotors at 0
    teleop.speed = -0.05
    sim.advance(2.0)
    assert controller.plan.saturated and "backward" in controller.plan.reason
    assert sim.node.stepper.rotor_command == (0.0, 0.0)
    assert sim.spin_until(lambda: teleop.values().get("target_speed") == "-0.050000")
    values = teleop.values()
    assert values["rotor_speed_command"] == "0" and int(values["rotor_commands"]) > 0
    assert values["sim_ready"] == "True" and values["parameter_sets"] == "0"
    assert sim.never_failed, sim.failures


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_drives_the_rotors_with_the_friction_20_percent_off_the_map(vibro_sim_factory, rotor_map,
                                                                    factor):
    base = load_scenario(UNBALANCED).params
    sim = vibro_sim_factory(scenario=UNBALANCED, params={"mu_s": base.mu_s * factor,
                                                         "mu_k": base.mu_k * factor})
    _, teleop = controlled(sim, rotor_map)
    teleop.speed = ROTOR_TARGET
    sim.advance(ROTOR_SETTLE + 3.0)
    assert abs(sim.mean_speed(window=3.0) - ROTOR_TARGET) <= TOLERANCE * ROTOR_TARGET
    assert sim.never_failed, sim.failures


def test_a_step_down_asks_the_twin_and_holds_its_rotor_speed(vibro_sim_factory, rotor_map):
    # friction 20 % below the map's: at the step down to 0.05 m/s the controller fits the
    # twin to the run since the rest (in its worker thread), brakes, then holds the twin's
    # rotor speed. The lockstep sim waits (sim time stands still) while the twin is busy.
    base = load_scenario(UNBALANCED).params
    sim = vibro_sim_factory(scenario=UNBALANCED, params={
        "mu_s": base.mu_s * 0.8, "mu_k": base.mu_k * 0.8, "excitation.unbalanced.speed": 0.0})
    controller, teleop = controlled(sim, rotor_map, scenario=str(UNBALANCED))
    assert controller.twin is not None
    sim.advance(REST + 0.5)                    # at rest: the twin's history starts
    for target in (0.10, ROTOR_TARGET):
        teleop.speed = target
        sim.advance(6.0)
    teleop.speed = TWIN_TARGET
    sim.advance(0.2)
    deadline = time.monotonic() + 120.0
    while (controller.twin.busy or controller.twin.last is None) and time.monotonic() < deadline:
        sim.advance(0.01)                      # one odom: the controller takes the answer
        time.sleep(0.05)
    sim.advance(6.0)
    assert sim.spin_until(lambda: teleop.values().get("twin_questions") == "1"
                          and teleop.values().get("braking") == "False")
    values = teleop.values()
    assert values["twin_error"] == "" and values["twin_target"] == "0.050000"
    # odom is the model's own travel: the fit lands on the sim's friction and level ground
    assert float(values["twin_friction_scale"]) == pytest.approx(0.8, abs=2e-3)
    assert abs(float(values["twin_incline"])) < math.radians(0.1)
    assert float(values["rotor_speed_command"]) == pytest.approx(
        float(values["twin_rotor_speed"]), abs=0.03)
    assert abs(sim.mean_speed(window=2.0) - TWIN_TARGET) <= TOLERANCE * TWIN_TARGET
    assert sim.never_failed, sim.failures


@pytest.mark.vibro_sim(scenario=UNBALANCED, namespace="/robot1", real_time_factor=2.0,
                       params={"sensors.tracked_pose.enabled": True})
def test_drives_an_unbalanced_sim_process_on_the_tracked_pose(vibro_sim_process, ros_env):
    # over DDS, as on hardware: the loop sees only the lab's tracked pose (noise, latency),
    # and the rotors stop one command_timeout after the controller goes silent
    sim = vibro_sim_process
    with controller_process(sim, ros_env, "-p", f"scenario:={UNBALANCED}",
                            "-p", "position_source:=tracked_pose") as run:
        teleop = run.teleop
        # (sim_ready: here the sim's subscription to commands is matched; the sim's own
        # start command walks the robot until the controller's first 0 arrives, which on a
        # loaded machine may take a few tenths of a second of this sim's time)
        assert sim.run_until(lambda: teleop.feet_stuck(window=0.8), timeout_sim=3.0), \
            "held at rest before any cmd_vel"
        teleop.speed = ROTOR_TARGET
        sim.advance(ROTOR_SETTLE + 3.0)
        assert abs(sim.mean_speed(window=3.0) - ROTOR_TARGET) <= TOLERANCE * ROTOR_TARGET
        stops_at_the_command_timeout(sim, teleop)
    process, out = run.process, run.out
    assert process.returncode == 0, out
    assert re.search(r"speed map computed: \d+ rotor speeds x [\d.]+ s in [\d.]+ s", out), out
    assert "rotor speed commands" in out and "Traceback" not in out


@pytest.mark.vibro_sim(scenario=UNBALANCED, namespace="/robot1", real_time_factor=2.0)
def test_a_killed_controller_stops_the_rotors_within_the_command_timeout(vibro_sim_process,
                                                                          ros_env):
    # the rotor command stream is the controller's lease: killed, it sends nothing, and the
    # sim's watchdog stops the rotors one command_timeout (0.5 s of sim time) later
    sim = vibro_sim_process
    process = subprocess.Popen(
        controller_command("-p", "use_sim_time:=true", "-p", "diagnostics_rate:=10.0",
                           "-p", f"scenario:={UNBALANCED}", "-r", "__ns:=/robot1"),
        env=ros_env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        teleop = sim.add_node(Teleop(**sim.node_options()))
        assert sim.wait_matched(teleop.pub, timeout=60.0)
        assert sim.spin_until(lambda: teleop.values().get("ready") == "True"
                              and teleop.values().get("sim_ready") == "True", 60.0)
        teleop.speed = ROTOR_TARGET
        sim.advance(4.0)
        assert sim.mean_speed(window=1.0) > 0.05
        process.kill()
        process.wait(timeout=30)
        sim.advance(2.5)      # teleop still commands 0.15 m/s: nobody listens
        assert teleop.feet_stuck(window=1.0)
    finally:
        if process.poll() is None:
            process.kill()
        process.wait(timeout=30)
