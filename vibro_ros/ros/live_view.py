"""Live Foxglove view without foxglove_bridge: a Foxglove WebSocket server inside the sim
(PyPI ``foxglove-sdk``, started when the ``foxglove_port`` parameter is not 0).

It serves every topic the sim publishes as the same CDR bytes it puts on DDS (message
encoding ``cdr``, schema encoding ``ros2msg`` with ``MSG: pkg/Type`` sections, the recorder's
schema texts), the sim time (so Foxglove's clock is sim time), the node's parameters (get,
set: Foxglove's parameter panel changes the excitation live; refused sets come back unchanged)
and accepts client publishing on the sim's ``wrench`` topic (CDR): each message is decoded
first (:func:`vibro_ros.ros.convert.wrench_from_cdr`) and only a WrenchStamped is
republished on DDS, as the bytes rclpy makes of it, so the command takes the same path as any
ROS node's and no other subscriber of ``wrench`` ever gets a client's unchecked bytes.
Refused ones are counted by kind (the sim adds them to its ``rejected_*`` diagnostics) and
logged throttled.

Where the SDK falls short of live control it is helped: every client socket gets TCP_NODELAY
(without it small messages wait for ACKs, tens of ms), the per-client backlog is large enough
for a burst of every topic (the default drops messages), and a taken port is a clear error.
The SDK calls the listener from its own thread: parameter sets are handed to the executor's
thread (a zero-period timer on the steady clock, off until reset: timers work with every rclpy
executor, guard conditions not with the EventsExecutor) and waited for; client messages only
go to a publisher.
"""

from __future__ import annotations

import os
import queue
import socket
import threading

from geometry_msgs.msg import WrenchStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

from vibro_ros.exceptions import ConfigError
from vibro_ros.messages.schema import MessageDefinitions, normalize_type_name
from vibro_ros.ros import convert
from vibro_ros.ros.outputs import QOS, SimOutputs
from vibro_ros.ros.pacing import Throttle

BACKLOG = 8192           # messages per client: seconds of every topic at 100 Hz
SET_TIMEOUT = 2.0        # [s] wall a parameter set from a client waits for the executor
LOG_THROTTLE = 2.0       # [s] wall between two warnings about refused client messages
# Client channels kept per client: a client publishes on the one wrench topic; more (20,000 in
# one advertise message) is a flood, ignored at the cost of a dict look-up each.
MAX_CLIENT_CHANNELS = 16
TCP_ESTABLISHED = "01"   # state column of /proc/net/tcp


def import_foxglove():
    """The ``foxglove`` SDK module; ConfigError naming the package where it is missing."""
    try:
        import foxglove
    except ImportError as exc:
        raise ConfigError("foxglove_port is set but the foxglove-sdk package is not installed "
                          "(pip install -r requirements.txt)") from exc
    return foxglove


def set_nodelay(port: int) -> int:
    """TCP_NODELAY on every established socket of this process with local ``port``; returns
    how many were set (Linux: /proc)."""
    inodes = set()
    for table in ("/proc/self/net/tcp", "/proc/self/net/tcp6"):
        try:
            with open(table) as fh:
                rows = fh.read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            cols = row.split()
            if int(cols[1].rsplit(":", 1)[1], 16) == port and cols[3] == TCP_ESTABLISHED:
                inodes.add(cols[9])
    count = 0
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:[") and target[8:-1] in inodes:
            with socket.fromfd(int(fd), socket.AF_INET, socket.SOCK_STREAM) as sock:
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            count += 1
    return count


def _native(value):
    """A ROS parameter value as the plain Python value the SDK takes."""
    return list(value) if hasattr(value, "tolist") or isinstance(value, (list, tuple)) else value


class LiveView:
    """The Foxglove server of the sim ``node`` serving ``outputs`` (see the module docstring).

    ``port`` 0 picks a free port (see :attr:`port`); ``host`` is 127.0.0.1 unless configured."""

    def __init__(self, node: Node, outputs: SimOutputs, *, port: int, host: str) -> None:
        foxglove = import_foxglove()
        from foxglove.websocket import Capability

        self.node = node
        self.foxglove = foxglove
        self.context = foxglove.Context()
        defs = MessageDefinitions()
        self.channels = {}
        types = {topic: type(msg) for topic, msg in outputs.messages.items()}
        types.update(getattr(outputs, "sensor_types", {}))   # imu, tracked_pose (sensors_out)
        types["robot_description"] = type(outputs.description)
        for topic, cls in types.items():
            name = normalize_type_name(cls)
            schema = foxglove.Schema(name=name, encoding="ros2msg",
                                     data=defs.schema_text(name).encode())
            self.channels[topic] = foxglove.Channel(
                node.resolve_topic_name(topic), schema=schema, message_encoding="cdr",
                context=self.context)
        self._description = serialize_message(outputs.description)
        self.wrench_topic = node.resolve_topic_name("wrench")
        self._wrench = node.create_publisher(WrenchStamped, "wrench", QOS)
        self._client_channels: dict[tuple[int, int], bool] = {}   # the wrench channels kept
        self._advertised: dict[int, int] = {}   # client id -> channels kept
        self._clients_seen: set[int] = set()
        self._told: set[int] = set()            # clients told about refused channels
        self.channels_refused = 0               # client channels ignored (wrong topic, too many)
        self._notices: queue.Queue = queue.Queue()
        # Refused client messages by kind; the SDK's thread adds, the executor's takes.
        self._rejected: dict[str, int] = {}
        self._rejected_lock = threading.Lock()
        self._throttle = Throttle(LOG_THROTTLE)
        self._sets: queue.Queue = queue.Queue()
        self._wake = node.create_timer(0.0, self._apply_sets,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._wake.cancel()
        try:
            self.server = foxglove.start_server(
                name=f"vibro_ros {node.get_fully_qualified_name()}", host=host, port=port,
                capabilities=[Capability.ClientPublish, Capability.Parameters, Capability.Time],
                supported_encodings=["cdr"], server_listener=self, context=self.context,
                message_backlog_size=BACKLOG)
        except Exception as exc:  # the SDK raises a plain error for a bind failure
            raise ConfigError(f"foxglove_port {port} on {host} cannot be used: {exc} "
                              "(choose another port, or 0 = off)") from exc
        self.port = self.server.port
        self.channels["robot_description"].log(self._description)
        outputs.tap = self.log

    # ------------------------------------------------------------------ data
    def log(self, stamp_ns: int, encoded: dict[str, bytes]) -> None:
        """One publish instant: every topic's CDR bytes, and the server time."""
        channels = self.channels
        for topic, data in encoded.items():
            channels[topic].log(data, log_time=stamp_ns)
        self.server.broadcast_time(stamp_ns)

    def close(self) -> None:
        """Stop the server (safe twice)."""
        if self.server is not None:
            self.server.stop()
            self.server = None

    # ------------------------------------------------------------------ ServerListener
    def _new_client(self, client) -> None:
        """TCP_NODELAY for a client's socket, once per client (it re-read /proc/net/tcp for
        every channel a client advertised: 20,000 of them kept the SDK's thread for a minute)."""
        if client.id not in self._clients_seen:
            self._clients_seen.add(client.id)
            set_nodelay(self.port)

    def on_subscribe(self, client, channel) -> None:
        self._new_client(client)
        if channel.topic == self.channels["robot_description"].topic():
            self.channels["robot_description"].log(self._description)   # latched, as on DDS

    def on_unsubscribe(self, client, channel) -> None:
        return None

    def on_client_advertise(self, client, channel) -> None:
        """A client channel: kept when it is the sim's wrench topic (cdr), at most
        MAX_CLIENT_CHANNELS per client; every other one is ignored, counted, and the client
        told once (from the executor's thread: the SDK refuses calls from inside its own)."""
        self._new_client(client)
        ok = channel.topic == self.wrench_topic and channel.encoding == "cdr"
        count = self._advertised.get(client.id, 0)
        if count >= MAX_CLIENT_CHANNELS or not ok:
            self.channels_refused += 1
            if client.id not in self._told:
                self._told.add(client.id)
                self._notice(f"only {self.wrench_topic} (cdr) can be published to this sim, on "
                             f"at most {MAX_CLIENT_CHANNELS} channels per client; not "
                             f"{channel.topic[:100]} ({channel.encoding[:20]}), nor any more")
            return
        self._advertised[client.id] = count + 1
        self._client_channels[(client.id, channel.id)] = True

    def _notice(self, text: str) -> None:
        """A warning status for the clients, sent from the executor's thread."""
        self._notices.put(text)
        self._wake.reset()

    def on_client_unadvertise(self, client, client_channel_id: int) -> None:
        if self._client_channels.pop((client.id, client_channel_id), None) is not None:
            self._advertised[client.id] = max(0, self._advertised.get(client.id, 1) - 1)

    def on_message_data(self, client, client_channel_id: int, data: bytes) -> None:
        if not self._client_channels.get((client.id, client_channel_id)):
            return
        msg, reason = convert.wrench_from_cdr(data)
        if msg is None:
            kind = reason.partition(":")[0]
            with self._rejected_lock:
                self._rejected[kind] = self._rejected.get(kind, 0) + 1
            if self._throttle.ready("rejected"):
                self.node.get_logger().warning(
                    f"rejected a wrench command from Foxglove client {client.id}: {reason}")
            return
        self._wrench.publish(msg)     # the sim's own subscription takes it from DDS

    def count_rejected(self, stats) -> None:
        """Add the client messages refused since the last call to the sim's ``stats``
        (RunStats: commands received, rejected by kind), in the executor's thread."""
        for kind, count in self.take_rejected().items():
            stats.commands += count
            for _ in range(count):
                stats.reject(kind)

    def take_rejected(self) -> dict[str, int]:
        """Client messages refused since the last call, by kind (REJECT_MALFORMED, ...)."""
        with self._rejected_lock:
            taken, self._rejected = self._rejected, {}
        return taken

    def on_get_parameters(self, client, param_names, request_id=None):
        return self._parameters(param_names)

    def on_set_parameters(self, client, parameters, request_id=None):
        done = threading.Event()
        changes = [Parameter(p.name, value=p.get_value()) for p in parameters]
        self._sets.put((changes, done))
        self._wake.reset()
        done.wait(SET_TIMEOUT)
        return self._parameters([p.name for p in parameters])

    def on_parameters_subscribe(self, param_names) -> None:
        return None

    def on_parameters_unsubscribe(self, param_names) -> None:
        return None

    def on_connection_graph_subscribe(self) -> None:
        return None

    def on_connection_graph_unsubscribe(self) -> None:
        return None

    def on_playback_control_request(self, playback_control_request):
        return None

    # ------------------------------------------------------------------ parameters
    def _parameters(self, names) -> list:
        node = self.node
        names = list(names) or sorted(node.get_parameters_by_prefix(""))
        return [self.foxglove.Parameter(name, value=_native(node.get_parameter(name).value))
                for name in names if node.has_parameter(name)]

    def _apply_sets(self) -> None:
        """In the executor's thread: apply the queued client sets (refused ones are counted
        and logged by the node as any refused set) and tell every client the values.

        The timer is cancelled before the queues are read: a set queued after that resets it
        again, so none waits for a later one."""
        self._wake.cancel()
        while self.server is not None:
            try:
                text = self._notices.get_nowait()
            except queue.Empty:
                break
            self.server.publish_status(text, self.foxglove.StatusLevel.Warning)
        while True:
            try:
                changes, done = self._sets.get_nowait()
            except queue.Empty:
                return
            try:
                self.node.set_parameters([p for p in changes if self.node.has_parameter(p.name)])
            except Exception as exc:  # a value rclpy cannot take at all: the values stay
                self.node.get_logger().warning(f"foxglove parameter set refused: {exc}")
            finally:
                done.set()
            if self.server is not None:
                self.server.publish_parameter_values(self._parameters([p.name for p in changes]))
