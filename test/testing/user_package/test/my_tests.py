"""The user's tests: plain pytest, the vibro_ros plugin's fixtures, nothing else."""

import os

import pytest

from my_robot.nodes import Cruise, Pusher

GENERATOR_OFF = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}
MAPS = []   # the controllers' maps across the tests of this session


@pytest.mark.vibro_sim(namespace="/robot1", params=GENERATOR_OFF)
def test_pusher_drives_the_robot_in_its_namespace(vibro_sim):
    node = vibro_sim.add_node(Pusher(**vibro_sim.node_options()))
    assert node.pub.topic_name == "/robot1/wrench"
    vibro_sim.advance(2.0)
    assert vibro_sim.distance > 0.05


@pytest.mark.parametrize("speed", [0.1, 0.05])
@pytest.mark.vibro_sim(namespace="/robot2")
def test_cruise_over_cmd_vel(vibro_sim, vibro_speed_controller, speed):
    controller = vibro_speed_controller(vibro_sim)
    MAPS.append(controller.speed_map)
    vibro_sim.add_node(Cruise(speed, **vibro_sim.node_options()))
    vibro_sim.advance(6.0)
    assert abs(vibro_sim.mean_speed(2.0) - speed) < 0.2 * speed
    assert all(m is MAPS[0] for m in MAPS)   # computed once for the session


@pytest.mark.skipif(os.environ.get("MY_ROBOT_FAIL") != "1", reason="fails on purpose only")
def test_fails_on_purpose(vibro_sim):
    vibro_sim.advance(0.5)
    assert vibro_sim.distance < 0.0


@pytest.mark.vibro_sim(namespace="/robot3", params=GENERATOR_OFF, real_time_factor=0.0)
def test_pusher_against_the_sim_in_its_own_process(vibro_sim_process):
    node = vibro_sim_process.add_node(Pusher(**vibro_sim_process.node_options()))
    assert node.pub.topic_name == "/robot3/wrench"
    vibro_sim_process.advance(1.0)
    assert vibro_sim_process.distance > 0.0
