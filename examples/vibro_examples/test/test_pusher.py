"""The pusher against the virtual robot, through the public harness only (vibro_ros.testing).

The sim's built-in excitation is off, so the pusher's wrench is the only force driving the
robot; 200 N forward is above the static friction limit (mu_s * m1 * g = 176.6 N in the
default scenario), so a push makes the body slide.
"""

from __future__ import annotations

import pytest

from vibro_ros.testing import Mode
from vibro_examples.pusher import Pusher

GENERATOR_OFF = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}
TARGET = 0.1      # [m/s]
FORCE = 200.0     # [N]

pytestmark = pytest.mark.vibro_sim(params=GENERATOR_OFF)


def pusher(sim, target: float = TARGET, force: float = FORCE) -> Pusher:
    return sim.add_node(Pusher(**sim.node_options(target_speed=target, force=force)))


def test_holds_the_speed_below_its_target(vibro_sim):
    """Bang-bang: it switches between pushing and letting go, and the mean speed stays in
    a band under the target (it only pushes once the robot is already too slow)."""
    node = pusher(vibro_sim)
    vibro_sim.advance(6.0)
    assert vibro_sim.never_failed
    assert node.pushes > 100 and node.releases > 100
    speed = vibro_sim.mean_speed(3.0)
    assert 0.6 * TARGET < speed < TARGET, speed


def test_zero_target_never_moves_the_robot(vibro_sim):
    node = pusher(vibro_sim, target=0.0)
    vibro_sim.advance(2.0)
    assert node.pushes == 0 and node.releases == 200     # one answer per odom (100 Hz)
    assert vibro_sim.distance == 0.0 and vibro_sim.mode == Mode.STICK
    assert vibro_sim.contact.friction == pytest.approx(0.0, abs=1e-9)


def test_reaches_half_a_metre_within_ten_seconds(vibro_sim):
    pusher(vibro_sim)
    assert vibro_sim.run_until(lambda: vibro_sim.odom.x >= 0.5, timeout_sim=10.0)
    assert 0.5 / TARGET < vibro_sim.sim_time < 10.0     # it never goes faster than the target
    assert vibro_sim.never_failed


def test_the_same_run_twice_gives_the_same_odom_bit_for_bit(vibro_sim_factory):
    streams = []
    for _ in range(2):
        sim = vibro_sim_factory()
        pusher(sim)
        sim.advance(3.0)
        streams.append(list(sim.odom_stream))
        sim.close()
    assert len(streams[0]) == 300 and streams[0] == streams[1]


@pytest.mark.vibro_sim(params=GENERATOR_OFF, real_time_factor=1.0)
def test_pusher_against_the_sim_in_its_own_process(vibro_sim_process):
    """Across processes a reply lands when the scheduler lets it, so the push may last a few
    instants too long: the check is that the loop closes (it pushes and lets go) and moves
    the robot, not a speed band. In real time, with a push just above static friction, the
    lag stays small (a late release at full push can overshoot into a model failure)."""
    node = pusher(vibro_sim_process, force=190.0)
    vibro_sim_process.advance(3.0)
    assert node.pushes > 20 and node.releases > 20
    assert vibro_sim_process.never_failed
    assert vibro_sim_process.mean_speed(2.0) > 0.3 * TARGET
