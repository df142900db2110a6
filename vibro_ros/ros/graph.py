"""What the sim checks in the ROS graph at start: another node of the same name."""

from __future__ import annotations

import os
import time

from rclpy.node import Node

# [s] wall after its start during which a sim refuses to run when another node of its name
# is in the graph. Discovery on loopback takes well under a second on an idle machine, but a
# second sim started on a 2-core box busy with compiles missed the first within 3 s. After
# the window, a sim keeps running when a newcomer of its name appears: the newcomer refuses.
# Two sims started within WINDOW of each other may both refuse.
WINDOW = 5.0
INTERVAL = 0.05         # [s] wall between two looks at the graph


def full_name(name: str, namespace: str) -> str:
    """``/ns/name`` from a node's name and namespace."""
    return f"{namespace.rstrip('/')}/{name}"


class StartupCheck:
    """Looks for another node of ``node``'s full name while the node starts (see WINDOW)."""

    def __init__(self, node: Node) -> None:
        self.node = node
        self.fqn = node.get_fully_qualified_name()
        self.conflict: str | None = None
        now = time.monotonic()
        self._end = now + WINDOW
        self._next = now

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
        return False
