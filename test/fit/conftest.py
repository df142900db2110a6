"""Fixtures of the fit's tests: bags recorded by the sim node itself (in-process, no timer,
wrench commands handed to its callback as CDR, as DDS would deliver them)."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
SAMPLE = REPO_ROOT / "bags" / "default_10s"


def record_sim(path: Path, context, seconds: float, commands=(), overrides=()) -> None:
    """Record ``seconds`` of the sim into the bag ``path``; ``commands``: (t [s], fx, fz) wrench
    commands given at those sim times; ``overrides``: (name, value) ROS parameters."""
    from geometry_msgs.msg import WrenchStamped
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message

    from vibro_ros.ros.sim_node import VibroSim

    node = VibroSim(run_timer=False, context=context, parameter_overrides=[
        Parameter("record", value=str(path)), Parameter("real_time_factor", value=0.0),
        *(Parameter(k, value=v) for k, v in overrides)])
    try:
        for t, fx, fz in sorted(commands):
            node.advance(t - node.sim_time)
            msg = WrenchStamped()
            msg.wrench.force.x, msg.wrench.force.z = fx, fz
            node.wrench_callback(serialize_message(msg))
        node.advance(seconds - node.sim_time)
    finally:
        node.close()
        node.destroy_node()


@pytest.fixture
def sim_bag(tmp_path, ros_context):
    """A factory: ``sim_bag(seconds, commands=(), overrides=())`` -> the bag's path."""
    def make(seconds, commands=(), overrides=(), name="run"):
        path = tmp_path / name
        record_sim(path, ros_context, seconds, commands, overrides)
        return path
    return make
