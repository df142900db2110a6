"""A fuzzing publisher, a process of its own: publishes seeded hostile payloads
(vibro_ros.testing.fuzz: random bytes, mutated and extreme serializations) raw on ROS topics.

    .venv/bin/python scripts/campaign_fuzz.py --seed 22 --cases 300 \\
        /wrench=geometry_msgs/msg/WrenchStamped /cmd_vel=geometry_msgs/msg/Twist

For each TOPIC=TYPE[@N] it waits (at most ``--wait`` s) for N subscribers (default 1: name
every reader that must see the payloads, e.g. a recorder as well as the node), then publishes the
cases as they are (``publisher.publish(bytes)``), ``--rate`` a second, and prints
``sent N (M the rmw would not send)`` at the end. DDS as the environment sets it (loopback only).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

import rclpy
from rclpy.qos import QoSProfile

from vibro_ros.testing import fuzz


def message_class(type_name: str) -> type:
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("topics", nargs="+", metavar="TOPIC=TYPE[@N]")
    parser.add_argument("--seed", type=int, default=22)
    parser.add_argument("--cases", type=int, default=300, help="payloads per topic")
    parser.add_argument("--rate", type=float, default=500.0, help="payloads per second")
    parser.add_argument("--wait", type=float, default=30.0)
    args = parser.parse_args(argv)
    rclpy.init(args=[], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node(f"campaign_fuzz_{args.seed}")
    streams = []
    for item in args.topics:
        topic, _, type_name = item.partition("=")
        type_name, _, readers = type_name.partition("@")
        cls = message_class(type_name)
        pub = node.create_publisher(cls, topic, QoSProfile(depth=1000))
        streams.append((pub, int(readers or 1), list(fuzz.cases(cls, args.seed, args.cases))))
    deadline = time.monotonic() + args.wait
    while (any(p.get_subscription_count() < readers for p, readers, _ in streams)
           and time.monotonic() < deadline):
        time.sleep(0.01)
    sent = unsendable = 0
    for i in range(args.cases):
        for pub, _, cases in streams:
            try:
                pub.publish(cases[i])
                sent += 1
            except RuntimeError:         # rmw will not send it (an empty payload, say)
                unsendable += 1
        time.sleep(len(streams) / args.rate)
    time.sleep(0.5)                      # reliable readers take what is in flight
    print(f"sent {sent} ({unsendable} the rmw would not send)", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
