"""The robot's own sensors in a test: read the IMU, the rotor encoder and the tracked pose as
a stack would, and inject hardware faults, with either harness (docs/testing.md)::

    @pytest.mark.vibro_sim(params={"sensors.seed": 3, "sensors.imu.accel.noise_density": 0.0})
    def test_my_estimator(vibro_sim):
        sensors = read_sensors(vibro_sim)
        vibro_sim.advance(1.0)
        assert len(sensors.imu) == 200 and sensors.imu[-1].accel[2] > 9.0
        inject_fault(vibro_sim, "dropout", sensor="imu", duration=0.5)   # from now
        vibro_sim.advance(1.0)

Seeds and noise are ordinary sim parameters (``sensors.*``, docs/ros_interface.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from sensor_msgs.msg import Imu, JointState

from vibro_ros.testing.isolation import HarnessError
from vibro_ros.testing.observe import stamp_seconds

QOS = QoSProfile(depth=1000)     # reliable: every sample of a lockstep run
FAULT_KINDS = ("dropout", "latency_spike", "stuck_rotor")


@dataclass(frozen=True)
class ImuSample:
    """One IMU message: t its stamp [s] (when it was sampled), accel the specific force
    (x, y, z) [m/s^2] and gyro the angular velocity (x, y, z) [rad/s] in imu_link."""

    t: float
    accel: tuple[float, float, float]
    gyro: tuple[float, float, float]


@dataclass(frozen=True)
class EncoderSample:
    """One encoder message: t [s], the rotor joints' names, angles [rad] and speeds [rad/s]."""

    t: float
    names: tuple[str, ...]
    angles: tuple[float, ...]
    speeds: tuple[float, ...]


@dataclass(frozen=True)
class PoseSample:
    """One tracked pose: t [s] (when it was measured), position (x, y, z) [m] in odom."""

    t: float
    position: tuple[float, float, float]


class SensorReader(Node):
    """Subscribes imu, tracked_pose, joint_states (the encoder's messages: those naming a
    rotor joint) and the sim's sensor status on /diagnostics; keeps every sample."""

    def __init__(self, context, namespace: str = "", name: str = "vibro_test_sensors") -> None:
        super().__init__(name, context=context, namespace=namespace,
                         start_parameter_services=False)
        self.imu: list[ImuSample] = []
        self.encoder: list[EncoderSample] = []
        self.poses: list[PoseSample] = []
        self.statuses: list[Any] = []           # DiagnosticStatus "<sim>: sensors", in order
        self._status = f"{self.get_namespace().rstrip('/')}/vibro_sim: sensors"
        self.create_subscription(Imu, "imu", self._imu, QOS)
        self.create_subscription(JointState, "joint_states", self._joints, QOS)
        self.create_subscription(PoseWithCovarianceStamped, "tracked_pose", self._pose, QOS)
        self.create_subscription(DiagnosticArray, "/diagnostics", self._diagnostics, QOS)

    def _imu(self, msg: Imu) -> None:
        a, w = msg.linear_acceleration, msg.angular_velocity
        self.imu.append(ImuSample(stamp_seconds(msg.header.stamp), (a.x, a.y, a.z),
                                  (w.x, w.y, w.z)))

    def _joints(self, msg: JointState) -> None:
        if any("rotor" in name for name in msg.name):
            self.encoder.append(EncoderSample(stamp_seconds(msg.header.stamp), tuple(msg.name),
                                              tuple(msg.position), tuple(msg.velocity)))

    def _pose(self, msg: PoseWithCovarianceStamped) -> None:
        p = msg.pose.pose.position
        self.poses.append(PoseSample(stamp_seconds(msg.header.stamp), (p.x, p.y, p.z)))

    def _diagnostics(self, msg: DiagnosticArray) -> None:
        self.statuses += [s for s in msg.status if s.name == self._status]

    def faults_reported(self) -> list[str]:
        """Every fault the sim reported starting (its diagnostics' ``fault_started``)."""
        out = []
        for status in self.statuses:
            values = {kv.key: kv.value for kv in status.values}
            out += [text for text in values.get("fault_started", "").split("; ") if text]
        return out


def read_sensors(sim) -> SensorReader:
    """A :class:`SensorReader` in ``sim``'s loop (a SimHarness or a SimProcess), in the sim's
    namespace; its subscriptions are matched when this returns."""
    namespace = getattr(sim.observer, "get_namespace", lambda: "")()
    return sim.add_node(SensorReader(sim.context, namespace))


def fault_parameters(kind: str, *, sensor: str = "", start: float = -1.0, duration: float,
                     latency: float | None = None) -> dict[str, Any]:
    """The sim parameters that inject fault ``kind`` (dropout, latency_spike, stuck_rotor)
    from ``start`` [s sim time; < 0: now] for ``duration`` [s]."""
    if kind not in FAULT_KINDS:
        raise HarnessError(f"fault kind {kind!r} is none of {list(FAULT_KINDS)}")
    base = f"sensors.faults.{kind}."
    values: dict[str, Any] = {base + "start": float(start), base + "duration": float(duration)}
    if kind != "stuck_rotor":
        values[base + "sensor"] = sensor
    elif sensor:
        raise HarnessError("a stuck rotor names no sensor")
    if latency is not None:
        if kind != "latency_spike":
            raise HarnessError("only a latency_spike has a latency")
        values[base + "latency"] = float(latency)
    return values


def inject_fault(sim, kind: str, **options) -> None:
    """Set fault ``kind`` on the in-process sim now (see :func:`fault_parameters`); raise
    HarnessError naming the reason when the sim refuses it."""
    node = getattr(sim, "node", None)
    if node is None:
        raise HarnessError("inject_fault needs the in-process SimHarness; pass "
                           "fault_parameters(...) as params to a SimProcess")
    values = fault_parameters(kind, **options)
    result = node.set_parameters_atomically([Parameter(k, value=v) for k, v in values.items()])
    if not result.successful:
        raise HarnessError(f"the sim refused the {kind} fault: {result.reason}")
