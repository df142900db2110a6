"""Fixtures of the fit's tests: bags recorded by the sim node itself (in-process, no timer,
wrench commands handed to its callback as CDR, as DDS would deliver them)."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
SAMPLE = REPO_ROOT / "bags" / "default_10s"


def record_sim(path: Path, context, seconds: float, commands=(), overrides=(), rotor=(),
               scenario=None) -> None:
    """Record ``seconds`` of the sim into the bag ``path``; ``commands``: (t [s], fx, fz) wrench
    commands given at those sim times; ``rotor``: (t [s], speed [rad/s]) rotor speed commands;
    ``overrides``: (name, value) ROS parameters; ``scenario``: a Scenario (default.yaml's when None)."""
    from geometry_msgs.msg import WrenchStamped
    from rclpy.parameter import Parameter
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64MultiArray

    from vibro_ros.ros.sim_node import VibroSim

    node = VibroSim(run_timer=False, context=context, scenario=scenario, parameter_overrides=[
        Parameter("record", value=str(path)), Parameter("real_time_factor", value=0.0),
        *(Parameter(k, value=v) for k, v in overrides)])
    try:
        events = [(t, "w", (fx, fz)) for t, fx, fz in commands] + [(t, "r", (w,)) for t, w in rotor]
        for t, kind, value in sorted(events):
            node.advance(t - node.sim_time)
            if kind == "w":
                msg = WrenchStamped()
                msg.wrench.force.x, msg.wrench.force.z = value
                node.wrench_callback(serialize_message(msg))
            else:
                node.rotors.callback(serialize_message(Float64MultiArray(data=list(value))))
        node.advance(seconds - node.sim_time)
    finally:
        node.close()
        node.destroy_node()


@pytest.fixture
def sim_bag(tmp_path, ros_context):
    """A factory: ``sim_bag(seconds, commands=(), overrides=(), rotor=(), scenario=None)`` -> the
    bag's path."""
    def make(seconds, commands=(), overrides=(), rotor=(), scenario=None, name="run"):
        path = tmp_path / name
        record_sim(path, ros_context, seconds, commands, overrides, rotor, scenario)
        return path
    return make
