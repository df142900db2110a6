"""``ros2 run vibro_ros play BAG``: publish a bag's topics with their recorded timing.

Every recorded payload is published as is (raw CDR) on its topic, offering the QoS its
publishers offered when it was recorded (rosbag2's rule). Messages go out at their log
times, scaled by ``--rate``, from ``--start-offset`` seconds into the bag; ``--loop``
repeats. A recorded /clock is replayed like any topic; with ``--clock HZ`` and no /clock in
the bag, /clock is published from the log times instead (as ``ros2 bag play --clock``),
so a stack with ``use_sim_time`` follows the replay.

A truncated or corrupt file, an unfinished bag or a path that is not a bag is refused with
an error saying what is wrong (see ``ros2 run vibro_ros recover``). SIGINT/SIGTERM stop the
replay between two messages; the summary is logged and the process exits 0.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any, Callable, Sequence

from rclpy.duration import Duration
from rclpy.node import Node

from vibro_ros.cli import ToolParser, program_name
from vibro_ros.exceptions import ConfigError, RecordingError
from vibro_ros.process import RosProcess, program_arguments, run_process
from vibro_ros.recording.qos import playback_profile
from vibro_ros.recording.reader import BagReader
from vibro_ros.recording.record_node import HelpFormatter, check_number, import_message

CLOCK_TOPIC = "/clock"
MAX_CLOCK_RATE = 1000.0  # [Hz] --clock above this would take the replay's whole time
NODE_NAME = "vibro_play"
# [s] wall: a pass of --loop lasts at least this long, so that a bag whose messages span no
# time (they used to go out at 38,000 a second) is replayed at most 1/MIN_LOOP_PERIOD times a
# second.
MIN_LOOP_PERIOD = 0.1


class Player(Node):
    """Publishes a bag's messages; :meth:`play` runs one pass (or loops)."""

    def __init__(self, bag: BagReader, options: argparse.Namespace, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self.bag = bag
        self.options = options
        self.publishers_by_topic: dict[str, Any] = {}
        wanted = options.topics or list(bag.topics)
        for name in wanted:
            topic = bag.topics.get(name)
            if topic is None:
                raise RecordingError(f"topic {name!r} is not in bag {bag.path} "
                                     f"(it has {sorted(bag.topics)})")
            if topic.message_encoding != "cdr":
                raise RecordingError(f"topic {name} is encoded {topic.message_encoding!r}, not cdr")
            try:
                cls = import_message(topic.type)
            except RecordingError as err:
                self.get_logger().warning(f"not replaying {name}: {err}")
                continue
            qos = playback_profile(topic.offered_qos_profiles).to_rclpy()
            self.publishers_by_topic[name] = self.create_publisher(cls, name, qos)
        self.clock_publisher = None
        if options.clock > 0:
            if CLOCK_TOPIC in bag.topics:
                self.get_logger().warning("bag has /clock; replaying it instead of --clock")
            else:
                from rosgraph_msgs.msg import Clock
                self.clock_publisher = self.create_publisher(Clock, CLOCK_TOPIC, 10)
        self.published = 0
        # bag start [ns], wall start, tick period, next tick [s] (not self._clock: rclpy's
        # Node keeps its ROS clock there, for get_clock and every parameter event's stamp)
        self._ticks = (0, 0.0, 0.0, 0.0)

    def wait_for_subscribers(self, timeout: float, sleep: Callable[[float], bool]) -> bool:
        """Wait until every publisher has a subscriber (RecordingError after ``timeout`` s);
        ``sleep(s)`` returns False when the process is told to stop (then this returns False)."""
        deadline = time.monotonic() + timeout
        while True:
            missing = [t for t, p in self.publishers_by_topic.items() if p.get_subscription_count() < 1]
            if not missing:
                return True
            if time.monotonic() > deadline:
                raise RecordingError(f"no subscriber after {timeout} s on: {', '.join(missing)}")
            if not sleep(0.01):
                return False

    def play(self, ok: Callable[[], bool]) -> int:
        """Publish the bag (repeatedly with --loop) while ``ok()``; returns messages published."""
        if self.bag.start_time is None:
            return 0
        first = self.bag.start_time + int(self.options.start_offset * 1e9)
        topics = list(self.publishers_by_topic)
        period = 1.0 / self.options.clock if self.clock_publisher is not None else 0.0
        while ok():
            wall0 = time.monotonic()
            self._ticks = (first, wall0, period, wall0)
            for message in self.bag.messages(start_time=first, topics=topics):
                if not self._wait(wall0 + (message.log_time - first) / 1e9 / self.options.rate, ok):
                    return self.published
                self.publishers_by_topic[message.topic].publish(message.data)
                self.published += 1
            if not self.options.loop:
                break
            if not self._wait(wall0 + MIN_LOOP_PERIOD, ok):
                return self.published
        if ok():
            self._wait_acked()
        return self.published

    def _wait(self, due: float, ok: Callable[[], bool]) -> bool:
        """Sleep until monotonic time ``due``, publishing /clock ticks on the way; False if stopped."""
        first, wall0, period, next_tick = self._ticks
        while True:
            now = time.monotonic()
            if period and next_tick <= min(now, due):
                self._publish_clock(first + int((next_tick - wall0) * self.options.rate * 1e9))
                next_tick += period
                self._ticks = (first, wall0, period, next_tick)
                continue
            if now >= due:
                return True
            time.sleep(min((min(due, next_tick) if period else due) - now, 0.1))
            if not ok():
                return False

    def _publish_clock(self, ns: int) -> None:
        from rosgraph_msgs.msg import Clock
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
        assert self.clock_publisher is not None
        self.clock_publisher.publish(msg)

    def _wait_acked(self) -> None:
        """Give reliable subscribers the last messages before the process exits."""
        for publisher in self.publishers_by_topic.values():
            publisher.wait_for_all_acked(Duration(seconds=2))


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    parser = ToolParser(prog=program_name("play"), description=__doc__.split("\n\n")[0],
                                     formatter_class=HelpFormatter)
    parser.add_argument("bag", help="bag directory (or one .mcap file)")
    parser.add_argument("-r", "--rate", type=float, default=1.0, help="replay speed factor")
    parser.add_argument("-l", "--loop", action="store_true",
                        help=f"repeat until stopped (a pass takes at least {MIN_LOOP_PERIOD:g} s)")
    parser.add_argument("--start-offset", type=float, default=0.0, help="seconds into the bag to start")
    parser.add_argument("--clock", type=float, default=0.0,
                        help=f"publish /clock from the log times at this rate [Hz] (0 = off, "
                             f"at most {MAX_CLOCK_RATE:g})")
    parser.add_argument("--topics", nargs="+", default=None, help="replay only these topics")
    parser.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="TIMEOUT",
                        help="first wait up to TIMEOUT s for a subscriber on every topic")
    options = parser.parse_args(argv)
    check_number(parser, "--rate", options.rate, 0, strict=True, high=1e6)
    check_number(parser, "--start-offset", options.start_offset, 0, high=1e9)
    check_number(parser, "--clock", options.clock, 0, high=MAX_CLOCK_RATE)
    check_number(parser, "--wait-for-subscribers", options.wait_for_subscribers, 0, high=1e6)
    return options


def main(args: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if args is None else args)
    try:
        own = program_arguments(argv)
    except ConfigError as err:   # bad ROS arguments
        print(f"play: {err}", file=sys.stderr)
        return 2
    options = parse_args(own)
    try:
        bag = BagReader(options.bag)
    except RecordingError as err:
        print(f"play: {err}", file=sys.stderr)
        return 2

    def build(process: RosProcess) -> Player:
        node = Player(bag, options)
        node.get_logger().info(f"playing {options.bag}: {len(node.publishers_by_topic)} topics, "
                               f"rate {options.rate:g}" + (", looping" if options.loop else ""))
        return node

    def work(process: RosProcess, executor, nodes) -> None:
        node = nodes[0]
        waited = (not options.wait_for_subscribers
                  or node.wait_for_subscribers(options.wait_for_subscribers, process.sleep))
        count = node.play(process.ok) if waited else 0
        stopped = " (stopped)" if process.stopping else ""
        node.get_logger().info(f"published {count} messages from {options.bag}{stopped}")

    try:
        return run_process("play", argv, build, work=work)   # 2: bad bag or option
    finally:
        bag.close()

if __name__ == "__main__":
    sys.exit(main())
