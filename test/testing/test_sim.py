"""The in-process harness: exact stepping in sim time, lockstep delivery, determinism,
options, failures and bad input."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
import yaml
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile

from vibro_ros.exceptions import SimulationError
from vibro_ros.ros.drive_node import Drive
from vibro_ros.testing import HarnessError, Mode, RosIsolation, SimHarness
from vibro_examples.pusher import Pusher

REPO_ROOT = Path(__file__).resolve().parents[2]
GENERATOR_OFF = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}


class OdomStampCheck(Node):
    """On sim time: a 100 Hz timer that notes the stamp of the latest odom it has and the
    time it fires at, and counts odom messages."""

    def __init__(self, **kwargs) -> None:
        super().__init__("odom_stamp_check", **kwargs)
        self.latest_ns = -1
        self.pairs: list[tuple[int, int]] = []   # (timer time, latest odom stamp) [ns]
        self.odom_count = 0
        self.create_subscription(Odometry, "odom", self.odom_callback, QoSProfile(depth=10))
        self.create_timer(0.01, self.timer_callback)

    def odom_callback(self, msg: Odometry) -> None:
        self.odom_count += 1
        self.latest_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec

    def timer_callback(self) -> None:
        self.pairs.append((self.get_clock().now().nanoseconds, self.latest_ns))


def test_advance_steps_exactly_and_every_node_takes_every_instant(vibro_sim):
    check = vibro_sim.add_node(OdomStampCheck(**vibro_sim.node_options()))
    assert vibro_sim.advance(1.234) == pytest.approx(1.234, abs=1e-12)
    assert vibro_sim.node.stats.steps == 1234
    assert len(vibro_sim.odom_stream) == check.odom_count == 123       # 100 Hz
    assert vibro_sim.odom.t == pytest.approx(1.23) and vibro_sim.mode in Mode
    # Each instant the data comes before the clock, so a timer sees its own instant's odom.
    assert len(check.pairs) == 123
    assert all(now == stamp for now, stamp in check.pairs)


@pytest.mark.parametrize("executor", ["events", "single"])
def test_a_timer_driven_node_is_answered_every_instant_and_runs_repeat(vibro_sim_factory,
                                                                        executor):
    digests = []
    for _ in range(2):
        sim = vibro_sim_factory(params=GENERATOR_OFF, executor=executor, bag=False)
        drive = sim.add_node(Drive(**sim.node_options()))   # 100 Hz timer on /clock
        sim.advance(3.0)
        assert drive.published == sim.node.stats.commands == 300
        assert sim.node.stats.watchdog_timeouts == 0 and sim.never_failed
        digests.append(hashlib.sha256(b"".join(sim.odom_stream)).hexdigest())
        sim.close()
    assert digests[0] == digests[1]


def test_both_executors_give_the_same_stream(vibro_sim_factory):
    streams = []
    for executor in ("events", "single"):
        sim = vibro_sim_factory(params=GENERATOR_OFF, executor=executor, bag=False)
        sim.add_node(Pusher(**sim.node_options(target_speed=0.1, force=200.0)))
        sim.advance(2.0)
        streams.append(list(sim.odom_stream))
        sim.close()
    assert streams[0] == streams[1]


def test_run_until_stops_at_the_predicate_or_the_sim_time_limit(vibro_sim):
    assert vibro_sim.run_until(lambda: vibro_sim.odom.t >= 0.5, timeout_sim=2.0)
    assert vibro_sim.sim_time == pytest.approx(0.5)
    assert not vibro_sim.run_until(lambda: False, timeout_sim=0.25)
    assert vibro_sim.sim_time == pytest.approx(0.75)


def test_checks_travel_and_mean_speed(vibro_sim):
    vibro_sim.advance(3.0)       # the default scenario walks forward on its own generator
    odom = vibro_sim.odom
    assert vibro_sim.distance == pytest.approx(odom.x, abs=1e-12) and odom.x > 0.1
    assert vibro_sim.mean_speed(3.0 - 0.01) == pytest.approx((odom.x - 0.0) / 2.99, rel=0.05)
    assert vibro_sim.contact.t == odom.t and vibro_sim.never_failed
    with pytest.raises(ValueError, match="longer than the odom received"):
        vibro_sim.mean_speed(10.0)


@pytest.mark.vibro_sim(params={"publish_rate": 50.0}, namespace="/robot1")
def test_marker_options_reach_the_sim(vibro_sim):
    pusher = vibro_sim.add_node(Pusher(**vibro_sim.node_options()))
    vibro_sim.advance(1.0)
    assert len(vibro_sim.odom_stream) == 50 and pusher.pushes + pusher.releases == 50
    assert vibro_sim.node.get_namespace() == "/robot1"


def test_a_model_failure_stops_stepping_and_is_reported(vibro_sim, monkeypatch):
    stepper = vibro_sim.node.stepper
    real_step = stepper.step

    def failing_step(force, *, record=True):
        if stepper.time >= 0.5225:
            raise SimulationError("the suspension bottomed out (injected)")
        return real_step(force, record=record)

    monkeypatch.setattr(stepper, "step", failing_step)
    assert vibro_sim.never_failed
    assert not vibro_sim.run_until(lambda: False, timeout_sim=2.0)   # stops at the failure
    assert vibro_sim.sim_time == pytest.approx(0.53)                   # its publish instant
    assert not vibro_sim.never_failed
    (failure,) = vibro_sim.failures
    assert "bottomed out (injected)" in failure and "0.523" in failure
    assert vibro_sim.advance(1.0) == pytest.approx(1.53)   # sim time runs on (frozen state)


def test_bad_input_is_refused_with_the_reason(vibro_sim):
    with pytest.raises(ValueError, match="seconds must be >= 0"):
        vibro_sim.advance(-1.0)
    with pytest.raises(ValueError, match="timeout_sim"):
        vibro_sim.run_until(lambda: True, timeout_sim=0.0)
    with RosIsolation() as other:
        stranger = Node("stranger", context=other.context)
        with pytest.raises(HarnessError, match="another context"):
            vibro_sim.add_node(stranger)
        stranger.destroy_node()


def test_publish_rate_must_divide_the_physics_rate(vibro_isolation):
    with pytest.raises(HarnessError, match="not a whole multiple"):
        SimHarness(vibro_isolation.context, params={"publish_rate": 300.0})
    with pytest.raises(ValueError, match="executor"):
        SimHarness(vibro_isolation.context, executor="multi")


def test_a_scenario_file_gives_the_defaults_and_params_override_it(vibro_sim_factory, tmp_path):
    document = yaml.safe_load((REPO_ROOT / "config" / "default.yaml").read_text())
    (section,) = document.values()
    section["ros__parameters"]["publish_rate"] = 50.0
    scenario = tmp_path / "fifty.yaml"
    scenario.write_text(yaml.safe_dump(document))
    sim = vibro_sim_factory(scenario=scenario, bag=False)
    sim.advance(1.0)
    assert len(sim.odom_stream) == 50
    sim.close()
    sim = vibro_sim_factory(scenario=scenario, params={"publish_rate": 20.0}, bag=False)
    sim.advance(1.0)
    assert len(sim.odom_stream) == 20
