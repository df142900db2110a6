"""Helpers of the sim-node tests (imported by test/ros/conftest.py and the tests)."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile

REPO_ROOT = Path(__file__).resolve().parents[2]
# Subprocess waits [s]: generous, as a 2-core CI box may be busy with other tests.
PROCESS_TIMEOUT = 60.0


class Probe(Node):
    """A test node: ``listen(topic, type)`` keeps every message in ``received[topic]`` and
    its arrival time (``time.monotonic()``) in ``arrived[topic]``."""

    def __init__(self, context, name: str = "probe", **kwargs) -> None:
        super().__init__(name, context=context, **kwargs)
        self.received: dict[str, list] = defaultdict(list)
        self.arrived: dict[str, list[float]] = defaultdict(list)

    def listen(self, topic: str, msg_type, depth: int = 1000):
        received, arrived = self.received[topic], self.arrived[topic]

        def callback(msg) -> None:
            received.append(msg)
            arrived.append(time.monotonic())

        return self.create_subscription(msg_type, topic, callback, QoSProfile(depth=depth))


def sim_overrides(**params) -> list[Parameter]:
    """Parameter overrides; keys use '__' for '.' (``excitation__x__amplitude=0.0``)."""
    return [Parameter(name.replace("__", "."), value=value) for name, value in params.items()]


def diagnostics_values(msg) -> dict[str, str]:
    """key -> value of the first status of a DiagnosticArray."""
    return {kv.key: kv.value for kv in msg.status[0].values}


def sim_command() -> list[str]:
    """The installed ``vibro-sim`` script next to this interpreter, else ``python -m``."""
    script = Path(sys.executable).parent / "vibro-sim"
    if script.is_file():
        return [str(script)]
    return [sys.executable, "-m", "vibro_ros.ros.sim_node"]


def finish(proc: subprocess.Popen, sig: int | None = signal.SIGINT) -> tuple[int, str]:
    """Send ``sig`` (None: just wait) and return (exit status, output)."""
    if sig is not None:
        proc.send_signal(sig)
    out, _ = proc.communicate(timeout=PROCESS_TIMEOUT)
    return proc.returncode, out
