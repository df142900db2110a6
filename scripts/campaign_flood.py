"""One wrench flooder of the campaign's attack 15.22, a process of its own: publishes
geometry_msgs/WrenchStamped on ``wrench`` as fast as it can, each with a frame id of random
letters, of a random length in ``--min-size``..``--max-size`` characters, until ``--seconds`` of wall time pass.

    .venv/bin/python scripts/campaign_flood.py --qos reliable|best_effort --seconds 10

It waits (at most ``--wait`` s) for a subscription of ``wrench`` in the graph (matched or not:
a best-effort flooder never matches the sim's reliable subscription) before flooding, prints
``ready`` then, and ``sent N`` at the end. DDS as the campaign sets it (loopback only).
"""

from __future__ import annotations

import argparse
import random
import string
import sys
import time

import rclpy
from geometry_msgs.msg import WrenchStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy

QOS = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}
VARIANTS = 16               # distinct pre-built messages: building a 64 kB string per send
                            # would slow the flooder, not the sim


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--qos", choices=sorted(QOS), default="reliable")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--min-size", type=int, default=30_000)
    parser.add_argument("--max-size", type=int, default=64_000)
    parser.add_argument("--wait", type=float, default=30.0)
    parser.add_argument("--seed", type=int, default=22)
    args = parser.parse_args(argv)
    rng = random.Random(args.seed)
    rclpy.init(args=[], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node(f"campaign_flood_{args.qos}_{args.seed}")
    pub = node.create_publisher(WrenchStamped, "wrench",
                                QoSProfile(depth=10, reliability=QOS[args.qos]))
    messages = []
    for _ in range(VARIANTS):
        msg = WrenchStamped()
        size = rng.randint(args.min_size, args.max_size)   # random letters: no compression helps
        msg.header.frame_id = "".join(rng.choices(string.ascii_letters, k=size))
        msg.wrench.force.x = 1.0
        messages.append(msg)
    deadline = time.monotonic() + args.wait
    while node.count_subscribers(pub.topic_name) == 0 and time.monotonic() < deadline:
        time.sleep(0.01)
    print("ready", flush=True)
    sent = 0
    end = time.monotonic() + args.seconds
    while time.monotonic() < end:
        pub.publish(messages[sent % VARIANTS])
        sent += 1
    print(f"sent {sent}", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
