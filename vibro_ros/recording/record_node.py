"""``ros2 run vibro_ros record``: record topics from the ROS graph into an MCAP bag.

By default it records the sim's topics (docs/ros_interface.md, "Topics") under
``--namespace``; or the topics given. A topic is subscribed once a publisher of it appears
(checked every ``--poll`` seconds), with the publisher's type (or ``--type
TOPIC=pkg/msg/Type``), as rosbag2's recorder does: an endpoint of a subscriber alone (a latched topic's listener started first) gives the
type but no QoS to ask for. Subscriptions are raw, so the exact CDR payload is stored; they ask
for the reliability and durability every publisher offers (a transient-local publisher's
latched message is delivered), with a deep queue so that nothing is dropped, and are made
again with the weaker policy when a publisher appears that offers less (never stronger: a
latched message would come twice). ``log_time`` is the receive time (the node's
clock under use_sim_time), ``publish_time`` the message's header stamp where it has one,
else the time the publisher sent it.

SIGINT or SIGTERM end the recording at once, as ``ros2 bag record`` does: the messages DDS
has already delivered are taken (for at most ``TAKE_LIMIT``, however busy the topics), every
message received is written, the bag is finalized (file summary and metadata.yaml) and the
process exits (:mod:`vibro_ros.process` keeps the ROS context valid until then).
After SIGKILL, ``ros2 run vibro_ros recover BAG`` restores everything up to the last
complete chunk (at most ``--flush-interval`` seconds are lost).
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import time
from datetime import datetime
from functools import partial
from typing import Any, Callable, Sequence

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.process import RosProcess, program_arguments, run_process
from vibro_ros.recording.derive import MalformedMessage, stamp_reader
from vibro_ros.recording.qos import QosProfile
from vibro_ros.recording.recorder import Recorder, resolve_topic
from vibro_ros.messages.schema import normalize_type_name
from vibro_ros.recording.bagfiles import BagExistsError
from vibro_ros.recording.writer import COMPRESSIONS, BagOptions

# The sim's topics (relative names resolve in --namespace); robot_description is latched, so
# a recorder started later still gets it. Without /tf in the graph, /tf is derived from odom.
SIM_TOPICS = ("/tf", "robot_description", "wrench", "odom", "contact", "friction_state",
              "contact_mode", "joint_states", "robot_markers", "/diagnostics", "/clock")
NODE_NAME = "vibro_record"
TAKE_LIMIT = 0.25  # [s] at most this long after the stop signal taking already delivered messages
LOG_THROTTLE = 2.0  # [s] between two warnings about malformed messages
# Smallest file splits: below them a split a second (or hundreds: --split-size 1 wrote 170
# files a second, each rewriting metadata.yaml) is the work, not the recording.
MIN_SPLIT_SIZE = 1024 * 1024       # [bytes] (the default chunk size)
MIN_SPLIT_DURATION = 1.0           # [s] of log time


def import_message(type_name: str) -> type:
    """The Python class of a message type, or a RecordingError saying why it is not importable."""
    name = normalize_type_name(type_name)
    package, _, cls_name = name.split("/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), cls_name)
    except (ImportError, AttributeError) as err:
        raise RecordingError(f"message type {name} is not importable here ({err})") from err


def subscription_qos(offers: Sequence[QosProfile], depth: int) -> QoSProfile:
    """What to ask of publishers: reliable / transient_local only if every publisher offers it."""
    reliable = bool(offers) and all(o.reliability == "reliable" for o in offers)
    latched = bool(offers) and all(o.durability == "transient_local" for o in offers)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _policies(qos: QoSProfile) -> str:
    reliability = "reliable" if qos.reliability == ReliabilityPolicy.RELIABLE else "best_effort"
    durability = ("transient_local" if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
                  else "volatile")
    return f"{reliability}, {durability}"


class RecordNode(Node):
    """Subscribes to the topics to record and hands every payload to a :class:`Recorder`."""

    def __init__(self, options: argparse.Namespace, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self.options = options
        topics = options.topics or SIM_TOPICS
        self.forced = {resolve_topic(t, options.namespace): normalize_type_name(ty)
                       for t, ty in options.types.items()}
        self.wanted = [resolve_topic(t, options.namespace) for t in topics]
        self.wanted += [t for t in self.forced if t not in self.wanted]
        bag = BagOptions(compression=options.compression, chunk_size=options.chunk_size,
                         overwrite=options.overwrite, split_size=options.split_size,
                         split_duration=round(options.split_duration * 1e9))
        self.recorder = Recorder(options.output, bag, derive_tf=not options.no_tf,
                                 flush_interval=options.flush_interval)
        for type_name in self.forced.values():  # an unknown --type fails before the bag exists
            import_message(type_name)
            self.recorder.definitions.schema_text(type_name)
        self.recorder.open()
        self.subscriptions_by_topic: dict[str, Any] = {}
        self.requested: dict[str, tuple] = {}   # topic -> (class, type, callback, asked QoS)
        self.skipped: set[str] = set()
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.receiving: set[str] = set()
        self.failed: RecordingError | None = None   # a write failed: the recording ends
        self.discover_callback()
        self.discovery_timer = self.create_timer(options.poll, self.discover_callback)
        self.get_logger().info(f"recording to {options.output}: {', '.join(self.wanted)}")

    def discover_callback(self) -> None:
        """Subscribe to every wanted topic that now has a publisher (its type from --type or
        the publisher), and adapt the subscriptions to publishers that came since."""
        for topic in self.wanted:
            if topic in self.skipped:
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if topic in self.subscriptions_by_topic:
                self.adapt(topic, infos)
                continue
            type_name = self.forced.get(topic) or (infos[0].topic_type if infos else None)
            if type_name is None:
                continue     # no publisher yet: its offered QoS decides the subscription
            try:
                type_name = normalize_type_name(type_name)
                offers = self.offers(infos, type_name)
                if offers:
                    self.subscribe(topic, type_name, offers)
            except RecordingError as err:
                self.skipped.add(topic)
                self.get_logger().error(f"not recording {topic}: {err}")

    @staticmethod
    def offers(infos: Sequence[Any], type_name: str) -> list[QosProfile]:
        """The QoS offered by the publishers (endpoint infos) of ``type_name``."""
        return [QosProfile.from_rclpy(i.qos_profile) for i in infos
                if normalize_type_name(i.topic_type) == type_name]

    def subscribe(self, topic: str, type_name: str, offers: Sequence[QosProfile]) -> None:
        """Subscribe to ``topic`` with what every publisher offers (``offers``, not empty)."""
        cls = import_message(type_name)
        self.recorder.add_topic(topic, type_name, list(offers))
        stamp = stamp_reader(self.recorder.definitions, type_name)
        callback = partial(self.message_callback, topic, stamp, self.clock_ns())
        qos = subscription_qos(offers, self.options.queue_depth)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            cls, topic, callback, qos, raw=True)
        self.requested[topic] = (cls, type_name, callback, qos)
        self.get_logger().info(f"subscribed to {topic} [{type_name}] "
                               f"({_policies(qos)}, as offered)")

    def adapt(self, topic: str, infos: Sequence[Any]) -> None:
        """Subscribe ``topic`` again, weaker, when a publisher offers less than it asks for
        (a reliable or transient-local request matches no best-effort or volatile writer)."""
        cls, type_name, callback, asked = self.requested[topic]
        offers = self.offers(infos, type_name)
        if not offers:
            return
        wanted = subscription_qos(offers, self.options.queue_depth)
        weaker = ((asked.reliability == ReliabilityPolicy.RELIABLE
                   and wanted.reliability != ReliabilityPolicy.RELIABLE)
                  or (asked.durability == DurabilityPolicy.TRANSIENT_LOCAL
                      and wanted.durability != DurabilityPolicy.TRANSIENT_LOCAL))
        if not weaker:
            return
        qos = QoSProfile(depth=asked.depth,
                         reliability=(asked.reliability if wanted.reliability == asked.reliability
                                      else ReliabilityPolicy.BEST_EFFORT),
                         durability=(asked.durability if wanted.durability == asked.durability
                                     else DurabilityPolicy.VOLATILE))
        self.destroy_subscription(self.subscriptions_by_topic.pop(topic))
        self.subscriptions_by_topic[topic] = self.create_subscription(
            cls, topic, callback, qos, raw=True)
        self.requested[topic] = (cls, type_name, callback, qos)
        self.get_logger().warning(f"{topic}: a publisher offers less than {_policies(asked)}; "
                                  f"subscribed again with {_policies(qos)}")

    def clock_ns(self) -> Callable[[], int]:
        """Receive time: when the node takes the message, on its ROS clock (sim time under
        use_sim_time, else system time), so that the file is in log-time order."""
        if self.sim_time:
            clock = self.get_clock()
            return lambda: clock.now().nanoseconds
        return time.time_ns

    def message_callback(self, topic: str, stamp: Callable[[bytes], int | None] | None,
                         now: Callable[[], int], data: bytes,
                         info: dict[str, int]) -> None:
        """Record one payload: publish_time is its header stamp, else when it was sent. A
        payload that is no serialization of its type (anyone on the domain can send any
        bytes) is recorded as it came, counted and logged (throttled): the bag stays complete."""
        malformed = False
        try:
            published = stamp(data) if stamp is not None else None
        except MalformedMessage as err:
            malformed, published = True, None
            self.get_logger().warning(f"recording a malformed message on {topic} as it came: "
                                      f"{err}", throttle_duration_sec=LOG_THROTTLE)
        if published is None:
            published = info["source_timestamp"]
        try:
            self.recorder.record_raw(topic, data, now(), published, malformed=malformed)
        except RecordingError as err:   # the bag cannot be written on (a full disk)
            self.failed = err
            return
        if topic not in self.receiving:
            # Once per topic: tells the user (and the tests) that data flows, not only that
            # the subscription exists (DDS matching takes a moment after subscribing).
            self.receiving.add(topic)
            self.get_logger().info(f"receiving {topic}")

    def take_delivered(self, executor: SingleThreadedExecutor, limit: float = TAKE_LIMIT) -> None:
        """After the stop signal: take what DDS has already delivered to the node (until
        nothing is ready, at most ``limit`` s of wall time, whatever publishers still send)."""
        self.destroy_timer(self.discovery_timer)
        deadline, idle = time.monotonic() + limit, 0
        while idle < 3 and time.monotonic() < deadline and self.context.ok():
            before = sum(self.recorder.received().values())
            executor.spin_once(timeout_sec=0.0)
            idle = idle + 1 if sum(self.recorder.received().values()) == before else 0

    def close(self) -> None:
        """Stop taking messages, finish the bag (safe to call twice), log what was recorded."""
        self.destroy_timer(self.discovery_timer)
        for subscription in self.subscriptions_by_topic.values():
            self.destroy_subscription(subscription)
        self.subscriptions_by_topic = {}
        self.recorder.close()
        received, written = self.recorder.received(), self.recorder.written()
        summary = ", ".join(f"{t}: {written.get(t, 0)}" for t in received)
        malformed = self.recorder.malformed()
        if malformed:
            summary += (f"; {sum(malformed.values())} malformed, recorded as they came ("
                        + ", ".join(f"{t}: {n}" for t, n in malformed.items()) + ")")
        logger = self.get_logger() if self.context.ok() else rclpy.logging.get_logger(NODE_NAME)
        level = logger.info if received == written else logger.error
        level(f"bag {self.options.output} closed, {sum(written.values())} messages ({summary})")


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows an option's default unless it has none or its help already says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.default is None or action.default == [] or "default" in (action.help or ""):
            return action.help or ""
        return super()._get_help_string(action)


def check_number(parser: argparse.ArgumentParser, name: str, value: float, low: float,
                 strict: bool = False, high: float = math.inf) -> None:
    """parser.error (one line, exit 2) unless ``value`` is finite and in range."""
    ok = math.isfinite(value) and (value > low if strict else value >= low) and value <= high
    if not ok:
        bound = f"{'>' if strict else '>='} {low:g}" + (f" and <= {high:g}" if high < math.inf else "")
        parser.error(f"{name} must be a finite number {bound}, got {value}")


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    parser = ToolParser(
        prog=program_name("record"), description=__doc__.split("\n\n")[0],
        formatter_class=HelpFormatter)
    parser.add_argument("topics", nargs="*", help="topics to record (default: the sim's topics)")
    parser.add_argument("-o", "--output", default=datetime.now().strftime("vibro_%Y_%m_%d-%H_%M_%S"),
                        help="bag directory to create")
    parser.add_argument("--namespace", default="/", help="namespace of relative topic names")
    parser.add_argument("--type", action="append", default=[], metavar="TOPIC=TYPE",
                        help="record TOPIC as TYPE without waiting for the graph")
    parser.add_argument("--compression", choices=sorted(COMPRESSIONS), default="zstd")
    parser.add_argument("--chunk-size", type=int, default=1024 * 1024, help="bytes per chunk")
    parser.add_argument("--split-size", type=int, default=0,
                        help=f"bytes per file (0 = one file; at least {MIN_SPLIT_SIZE})")
    parser.add_argument("--split-duration", type=float, default=0.0,
                        help=f"seconds of log time per file (0 = one file; at least "
                             f"{MIN_SPLIT_DURATION:g})")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing bag")
    parser.add_argument("--no-tf", action="store_true", help="do not derive /tf from odom")
    parser.add_argument("--queue-depth", type=int, default=1000, help="subscription queue depth")
    parser.add_argument("--flush-interval", type=float, default=1.0,
                        help="seconds between chunk flushes (what SIGKILL can lose; 0 = when full)")
    parser.add_argument("--poll", type=float, default=0.1, help="seconds between graph checks")
    options = parser.parse_args(argv)
    types = {}
    for item in options.type:
        topic, sep, type_name = item.partition("=")
        if not sep or not topic or not type_name:
            parser.error(f"--type wants TOPIC=pkg/msg/Type, got {item!r}")
        types[topic] = type_name
    options.types = types
    if not options.namespace.startswith("/"):
        parser.error(f"--namespace must be absolute, got {options.namespace!r}")
    check_number(parser, "--chunk-size", options.chunk_size, 1)
    check_number(parser, "--split-size", options.split_size, 0)
    check_number(parser, "--split-duration", options.split_duration, 0, high=1e9)
    if 0 < options.split_size < MIN_SPLIT_SIZE:
        parser.error(f"--split-size must be 0 (one file) or at least {MIN_SPLIT_SIZE} bytes, "
                     f"got {options.split_size}")
    if 0 < options.split_duration < MIN_SPLIT_DURATION:
        parser.error(f"--split-duration must be 0 (one file) or at least "
                     f"{MIN_SPLIT_DURATION:g} s, got {options.split_duration:g}")
    check_number(parser, "--queue-depth", options.queue_depth, 1)
    check_number(parser, "--flush-interval", options.flush_interval, 0, high=3600)
    check_number(parser, "--poll", options.poll, 0, strict=True, high=3600)
    return options


def main(args: Sequence[str] | None = None) -> int:
    """The program (``args`` None: the command line); with ``args`` also callable in-process."""
    code = record(list(sys.argv if args is None else args))
    if args is None:
        # The bag is finished and closed: skip the interpreter's teardown (the DDS participant,
        # every module; 0.3-0.7 s), so that the process ends right after the recording.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def record(argv: list[str]) -> int:
    """Record until SIGINT/SIGTERM; the exit status (0, 1 for a failed write, 2 for bad input)."""
    try:
        options = parse_args(program_arguments(argv))
    except ConfigError as err:   # bad ROS arguments
        print(f"record: {err}", file=sys.stderr)
        return 2

    def build(process: RosProcess) -> RecordNode:
        try:
            return RecordNode(options)
        except BagExistsError as err:
            raise ConfigError(f"{err}; choose another name or pass --overwrite") from None

    def work(process: RosProcess, executor, nodes) -> None:
        node = nodes[0]
        process.spin(executor, until=lambda: node.failed is not None)  # or SIGINT/SIGTERM
        process.finishing()
        if node.failed is None:
            node.take_delivered(executor)

    def finish(node: RecordNode) -> int:
        try:
            node.close()
        except RecordingError as err:
            print(f"record: {err}", file=sys.stderr)
            return 1
        if node.failed is not None:
            print(f"record: {node.failed}", file=sys.stderr)
            return 1
        return 0

    return run_process("record", argv, build, work=work, finish=finish)

if __name__ == "__main__":
    sys.exit(main())
