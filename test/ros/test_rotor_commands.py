"""The sim with the unbalanced exciter: rotor speed commands on ``commands`` (ros2_control's
forward_command_controller convention), the rotors in joint_states and the URDF, refusals
counted, the watchdog; and the ground's zones and incline as parameters and markers."""

from __future__ import annotations

import math

import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from visualization_msgs.msg import Marker, MarkerArray

from vibro_ros.ros import convert
from vibro_ros.ros.convert import REJECT_COUNT, REJECT_NON_FINITE, REJECT_TOO_LARGE

UNBALANCED = {"excitation__model": "unbalanced", "excitation__unbalanced__speed": 0.0}


def commander(executor, wait_matched, probe, *topics):
    subs = [probe.listen(name, msg_type) for name, msg_type in topics]
    pub = probe.create_publisher(Float64MultiArray, "commands", 10)
    assert wait_matched(executor, pub)
    for sub in subs:
        assert wait_matched(executor, sub)
    return pub


def send(executor, spin_until, sim, pub, *speeds):
    before = sim.stats.commands
    for values in speeds:
        pub.publish(Float64MultiArray(data=list(values)))
    assert spin_until(executor, lambda: sim.stats.commands == before + len(speeds))


def test_rotor_speed_commands_drive_the_rotors(make_sim, probe, executor, spin_until, wait_matched):
    """With the rotor's encoder off the sim's joint_states carry the rotors' true angle and
    speed (with it on, the encoder's readings take their place there)."""
    sim = make_sim(command_timeout=5.0, sensors__encoder__enabled=False, **UNBALANCED)
    pub = commander(executor, wait_matched, probe, ("joint_states", JointState))
    send(executor, spin_until, sim, pub, [30.0])           # one element: every rotor
    sim.advance(3.0)
    assert sim.stepper.state.rotor_speed == pytest.approx((30.0, 30.0), rel=1e-6)
    assert sim.stepper.state.x > 0.1                        # it walks on its rotors
    def last_truth():
        mine = [m for m in probe.received["joint_states"] if "exciter_rotor1" in m.name]
        return mine[-1] if mine and convert.stamp_to_ns(mine[-1].header.stamp) == 3_000_000_000 \
            else None
    assert spin_until(executor, lambda: last_truth() is not None)
    js = last_truth()
    rotors = [n for n in js.name if "rotor" in n]
    assert rotors == ["exciter_rotor1", "exciter_rotor2"]
    i = js.name.index("exciter_rotor1")
    state = sim.stepper.state
    assert js.position[i] == state.rotor_angle[0] and js.velocity[i] == state.rotor_speed[0]
    send(executor, spin_until, sim, pub, [20.0, -10.0])    # one per rotor
    sim.advance(3.0)
    assert sim.stepper.state.rotor_speed == pytest.approx((20.0, -10.0), rel=1e-6)
    assert 'name="exciter_rotor2" type="continuous"' in sim.outputs.description.data


def test_with_the_encoder_on_its_readings_are_the_rotor_joints(make_sim, probe, executor,
                                                               spin_until, wait_matched):
    sim = make_sim(**UNBALANCED)
    sub = probe.listen("joint_states", JointState)
    assert wait_matched(executor, sub)
    sim.advance(0.5)
    got = probe.received["joint_states"]
    assert spin_until(executor, lambda: any("exciter_rotor1" in m.name for m in got)
                      and sum("leg1_hinge" in m.name for m in got) == 50)
    assert all("exciter_rotor1" not in m.name for m in got if "leg1_hinge" in m.name)


def test_bad_rotor_commands_are_refused_and_counted(make_sim, probe, executor, spin_until,
                                                    wait_matched):
    sim = make_sim(**UNBALANCED)
    pub = commander(executor, wait_matched, probe)
    send(executor, spin_until, sim, pub, [math.nan], [61.0], [1.0, 2.0, 3.0], [])
    assert sim.stats.rejected == {REJECT_NON_FINITE: 1, REJECT_TOO_LARGE: 1, REJECT_COUNT: 2}
    sim.advance(0.5)
    assert sim.stepper.state.rotor_speed == (0.0, 0.0)     # nothing accepted


def test_the_watchdog_stops_the_rotors(make_sim, probe, executor, spin_until, wait_matched):
    sim = make_sim(command_timeout=0.2, **UNBALANCED)
    pub = commander(executor, wait_matched, probe)
    send(executor, spin_until, sim, pub, [40.0])
    sim.advance(0.1)
    assert sim.stats.watchdog_timeouts == 0 and sim.stepper.state.rotor_speed[0] > 0.0
    sim.advance(2.0)
    assert sim.stats.watchdog_timeouts == 1
    assert sim.stepper.state.rotor_speed[0] == pytest.approx(0.0, abs=1e-3)


def test_the_ideal_generator_refuses_rotor_commands(make_sim, probe, executor, spin_until,
                                                    wait_matched):
    sim = make_sim()
    pub = commander(executor, wait_matched, probe)
    send(executor, spin_until, sim, pub, [10.0])
    assert sim.stats.rejected == {"no rotors": 1}


def test_the_ground_comes_from_parameters_and_shows_in_the_markers(make_sim, probe, executor,
                                                                   spin_until, wait_matched):
    sim = make_sim(ground__incline=0.05, ground__zones=[0.2, 0.4, 0.3, 0.25])
    ground = sim.stepper.params.ground
    assert ground.incline == 0.05 and ground.flat_zones() == [0.2, 0.4, 0.3, 0.25]
    assert list(sim.get_parameter("ground.zones").value) == [0.2, 0.4, 0.3, 0.25]
    sub = probe.listen("robot_markers", MarkerArray)
    assert wait_matched(executor, sub)
    sim.advance(0.02)
    assert spin_until(executor, lambda: len(probe.received["robot_markers"]) >= 1)
    markers = probe.received["robot_markers"][-1].markers
    zone = next(m for m in markers if m.type == Marker.CUBE and m.scale.x == pytest.approx(0.2))
    assert zone.pose.position.x == pytest.approx(0.3)
    arrow = next(m for m in markers if m.type == Marker.ARROW)
    top, tip = arrow.points
    assert math.atan2(top.x - tip.x, top.z - tip.z) == pytest.approx(0.05)


def test_bad_ground_parameters_are_refused_in_one_line(make_sim):
    from vibro_ros.exceptions import ConfigError
    with pytest.raises(ConfigError, match="overlaps") as info:
        make_sim(ground__zones=[0.0, 1.0, 0.5, 0.4, 0.5, 2.0, 0.5, 0.4])
    assert "\n" not in str(info.value)
