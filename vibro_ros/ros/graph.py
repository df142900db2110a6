"""What the sim checks in the ROS graph at start: another node of the same name."""

from __future__ import annotations

import os
import time

from rclpy.node import Node

# [s] wall: the check ends this long after the node first sees any other node in the graph
# (discovery has then reached it), and at the latest WINDOW after the start. So a sim that
# has run for a while keeps running when a newcomer of its name appears (the newcomer
# refuses); two started within that time of each other may both refuse.
SETTLE = 0.5
WINDOW = 3.0
INTERVAL = 0.05         # [s] wall between two looks at the graph


def full_name(name: str, namespace: str) -> str:
    """``/ns/name`` from a node's name and namespace."""
    return f"{namespace.rstrip('/')}/{name}"


class StartupCheck:
    """Looks for another node of ``node``'s full name while the node starts (see SETTLE)."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.fqn = node.get_fully_qualified_name()
        self.conflict: str | None = None
        now = time.monotonic()
        self._end = now + WINDOW
        self._next = now
        self._settled = False

    def done(self) -> bool:
        """True once a conflict was found (``conflict`` says why) or the window ended."""
        now = time.monotonic()
        if self.conflict is not None or now > self._end:
            return self.conflict is not None
        if now < self._next:
            return False
        self._next = now + INTERVAL
        names = [full_name(n, ns) for n, ns in self.node.get_node_names_and_namespaces()]
        if names.count(self.fqn) > 1:
            domain = os.environ.get("ROS_DOMAIN_ID", "0")
            self.conflict = (f"another node named {self.fqn} already runs in ROS domain "
                             f"{domain}: start this one in another namespace (--ros-args -r "
                             "__ns:=/robot2) or domain")
            return True
        if not self._settled and any(name != self.fqn for name in names):
            self._settled = True
            self._end = min(self._end, now + SETTLE)
        return False
