"""What a test reads back from the sim, over DDS like any other node: the latest odom,
contact and contact mode as values, the odom stream, travel and mean speed, and the faults
the sim reported in diagnostics.

:class:`Observer` is a node in the test's executor; :class:`SimView` is the read-only part
shared by the in-process harness and the cross-process one.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import UInt8

from vibro_ros.model.state import Mode
from vibro_ros.testing.isolation import HarnessError

QOS = QoSProfile(depth=100)   # reliable, volatile: matches the sim's publishers


def stamp_seconds(stamp) -> float:
    """builtin_interfaces/Time -> seconds."""
    return stamp.sec + 1e-9 * stamp.nanosec


@dataclass(frozen=True)
class Odom:
    """The body at one publish instant (ROS axes: x forward, z up).

    t: sim time [s]; x: travel since the last reset [m]; z: height of the body's hinge above
    the ground [m]; vx, vz: velocity [m/s].
    """

    t: float
    x: float
    z: float
    vx: float
    vz: float

    @classmethod
    def from_msg(cls, msg: Odometry) -> "Odom":
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        return cls(stamp_seconds(msg.header.stamp), p.x, p.z, v.x, v.z)


@dataclass(frozen=True)
class Contact:
    """Ground reaction on the feet at one publish instant.

    t: sim time [s]; normal: normal force [N] (0 in flight); friction: friction force,
    forward positive [N].
    """

    t: float
    normal: float
    friction: float

    @classmethod
    def from_msg(cls, msg: WrenchStamped) -> "Contact":
        f = msg.wrench.force
        return cls(stamp_seconds(msg.header.stamp), f.z, f.x)


class Observer(Node):
    """Subscribes the sim's odom, contact, contact_mode, diagnostics and (``clock``) /clock,
    the first three as raw bytes, decoded only when asked for; keeps what the checks need."""

    def __init__(self, context, namespace: str = "", *, clock: bool = True,
                 name: str = "vibro_test_observer") -> None:
        super().__init__(name, context=context, namespace=namespace,
                         start_parameter_services=False)
        self.odom_stream: list[bytes] = []      # every odom message, as published (CDR)
        self._times: list[float] = []           # stamps [s] and pose x [m] of the first
        self._positions: list[float] = []       # len(self._times) of them, decoded on demand
        self.clock = 0.0                        # latest /clock [s]
        self.faults: list[str] = []             # each fault the diagnostics named
        self.model_failures = 0                 # the sim's count, from its diagnostics
        self.diagnostics: DiagnosticArray | None = None   # the latest
        self.diagnostics_received = 0
        self._contact: bytes | None = None
        self._mode: bytes | None = None
        raw = {"raw": True}
        self.create_subscription(Odometry, "odom", self.odom_callback, QOS, **raw)
        self.create_subscription(WrenchStamped, "contact", self.contact_callback, QOS, **raw)
        self.create_subscription(UInt8, "contact_mode", self.mode_callback, QOS, **raw)
        if clock:  # (the in-process harness reads sim time from the node itself)
            self.create_subscription(Clock, "/clock", self.clock_callback, QOS)
        # The sim publishes on the absolute /diagnostics (as do other nodes: a controller, an
        # aggregator); only its own status counts here.
        self._sim_status = f"{self.get_namespace().rstrip('/')}/vibro_sim: simulation"
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics_callback, QOS)

    def odom_callback(self, data: bytes) -> None:
        self.odom_stream.append(data)

    def history(self) -> tuple[list[float], list[float]]:
        """Stamps [s] and forward positions [m] of every odom received."""
        for data in self.odom_stream[len(self._times):]:
            msg = deserialize_message(data, Odometry)
            self._times.append(stamp_seconds(msg.header.stamp))
            self._positions.append(msg.pose.pose.position.x)
        return self._times, self._positions

    def contact_callback(self, data: bytes) -> None:
        self._contact = data

    def mode_callback(self, data: bytes) -> None:
        self._mode = data

    def clock_callback(self, msg: Clock) -> None:
        self.clock = stamp_seconds(msg.clock)

    def diagnostics_callback(self, msg: DiagnosticArray) -> None:
        statuses = [status for status in msg.status if status.name == self._sim_status]
        if not statuses:
            return
        self.diagnostics = msg
        self.diagnostics_received += 1
        for status in statuses:
            values = {kv.key: kv.value for kv in status.values}
            fault = values.get("fault", "")
            if status.level == DiagnosticStatus.ERROR and fault and fault not in self.faults:
                self.faults.append(fault)
            if values.get("model_failures", "0").isdigit():
                self.model_failures = max(self.model_failures, int(values["model_failures"]))

    @property
    def odom(self) -> Odom | None:
        return Odom.from_msg(deserialize_message(self.odom_stream[-1], Odometry)) \
            if self.odom_stream else None

    @property
    def contact(self) -> Contact | None:
        return Contact.from_msg(deserialize_message(self._contact, WrenchStamped)) \
            if self._contact is not None else None

    @property
    def mode(self) -> Mode | None:
        return Mode(deserialize_message(self._mode, UInt8).data) if self._mode is not None \
            else None

    def mean_speed(self, window: float) -> float:
        """Mean forward speed [m/s] over the last ``window`` [s] of sim time, from odom
        (travel between the last odom and the last one at least ``window`` older, divided by
        their time apart)."""
        if not window > 0:
            raise ValueError(f"window must be > 0 s, got {window!r}")
        times, positions = self.history()
        if not times or times[-1] - times[0] < window - 1e-9:
            span = times[-1] - times[0] if times else 0.0
            raise ValueError(f"window {window:g} s is longer than the odom received so far "
                             f"({span:g} s): advance further first")
        end = len(times) - 1
        start = bisect.bisect_right(times, times[end] - window + 1e-9) - 1
        return (positions[end] - positions[start]) / (times[end] - times[start])


class SimView:
    """What the in-process and the cross-process harness share: read-only helpers over
    ``self.observer`` (an :class:`Observer`) and the set-up of the test's nodes on
    ``self.context``."""

    observer: Observer
    context: Any

    def node_options(self, **parameters: Any) -> dict[str, Any]:
        """Keyword arguments for a node of the test: this context, the sim's namespace (so
        the node's relative names, ``wrench``, ``odom``, ``cmd_vel``, meet the sim's),
        ``use_sim_time`` and ``parameters`` as overrides
        (``MyNode(**sim.node_options(gain=2.0))``). For a node elsewhere, replace the
        namespace: ``MyNode(**{**sim.node_options(), "namespace": "/other"})``."""
        overrides = [Parameter("use_sim_time", value=True)]
        overrides += [Parameter(name, value=value) for name, value in parameters.items()]
        return {"context": self.context, "namespace": self.observer.get_namespace(),
                "parameter_overrides": overrides}

    def _adopt(self, node: Node) -> None:
        """Check that ``node`` was made on :attr:`context`, put it on sim time (its clock and
        timers follow the sim's /clock) and let the harness destroy it at close."""
        if node.context is not self.context:
            raise HarnessError(f"node {node.get_fully_qualified_name()} was made on another "
                               "context: pass context=sim.context to its constructor")
        if not node.get_parameter("use_sim_time").value:
            node.set_parameters([Parameter("use_sim_time", value=True)])
        self._own(node)

    @property
    def odom(self) -> Odom | None:
        """The latest odom received (None before the first publish instant)."""
        return self.observer.odom

    @property
    def contact(self) -> Contact | None:
        """The latest contact (ground reaction) received."""
        return self.observer.contact

    @property
    def mode(self) -> Mode | None:
        """The latest contact mode received (STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT)."""
        return self.observer.mode

    @property
    def odom_stream(self) -> list[bytes]:
        """Every odom message received, as the sim published it (CDR bytes), in order."""
        return self.observer.odom_stream

    def mean_speed(self, window: float) -> float:
        """Mean forward speed [m/s] over the last ``window`` [s] of sim time (from odom)."""
        return self.observer.mean_speed(window)
