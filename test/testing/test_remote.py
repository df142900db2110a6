"""The cross-process harness: the installed sim as a subprocess, the same helpers, its bag."""

from __future__ import annotations

import pytest

from vibro_ros.recording.reader import BagReader
from vibro_ros.testing import HarnessError, SimProcess
from vibro_examples.pusher import Pusher

GENERATOR_OFF = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}


def test_the_sim_process_answers_the_helpers_and_leaves_its_bag(vibro_isolation, tmp_path):
    bag = tmp_path / "bag"
    with SimProcess(vibro_isolation, params=GENERATOR_OFF, real_time_factor=0.0, bag=bag,
                    namespace="/robot1") as sim:
        pusher = sim.add_node(Pusher(**sim.node_options()))
        start = sim.sim_time
        assert sim.advance(1.0) >= start + 1.0
        assert sim.run_until(lambda: pusher.pushes > 10, timeout_sim=5.0)
        assert sim.never_failed and sim.odom.x == sim.distance
        assert pusher.get_namespace() == "/robot1"          # node_options() carries it
        robot = sim.scenario.params                         # the robot the process runs
        assert robot.excitation.x.amplitude == 0.0 and robot.excitation.y.amplitude == 0.0
    assert sim.returncode == 0                  # stopped by SIGINT: a clean exit
    assert (bag / "metadata.yaml").is_file() and (tmp_path / "bag.log").is_file()
    with BagReader(bag) as reader:
        assert {"/robot1/odom", "/robot1/wrench", "/clock"} <= set(reader.topics)


def test_a_sim_process_that_cannot_start_says_why(vibro_isolation, tmp_path):
    with pytest.raises(HarnessError, match="exited with status 2.*bag.log"):
        SimProcess(vibro_isolation, params={"physics_rate": -1.0}, bag=tmp_path / "bag")
    assert "physics_rate" in (tmp_path / "bag.log").read_text()
