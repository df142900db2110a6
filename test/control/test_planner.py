"""The planner's choices on hand-made maps: the smallest force reaching a speed, no gait past
lift-off, refusals that name the reachable range, the stop gait, the drive family."""

import math

import numpy as np
import pytest

from vibro_ros.control import Gait, Planner, SpeedMap, families


def make_map(curves):
    """curves: {(omega, angle_deg, y_phase): [(force, speed, lifts_off), ...]} -> SpeedMap."""
    gaits, speed, lift = [], [], []
    for (omega, deg, shift), rows in curves.items():
        a = math.radians(deg)
        for f, v, up in rows:
            gaits.append(Gait(f * math.cos(a), f * math.sin(a), omega, 0.0, shift))
            speed.append(v)
            lift.append(up)
    n = len(gaits)
    return SpeedMap(tuple(gaits), np.array(speed), np.array(lift), np.ones(n, bool), "test")


# proportional: 1 mm/s per N up to 400 N; knee: dead up to 100 N, then steep, lifts off at 250 N
PROPORTIONAL = [(f, f * 1e-3, False) for f in range(0, 450, 50)]
KNEE = [(0, 0.0, False), (50, 0.0, False), (100, 0.0, False), (150, 0.3, False),
        (200, 0.6, False), (250, 0.9, True), (300, 1.2, False)]


def test_smallest_force_reaching_the_speed_interpolates_along_the_family():
    p = Planner(make_map({(30.0, 30, 0.0): PROPORTIONAL}))
    plan = p.plan(0.125)
    assert plan.gait.force == pytest.approx(125.0)
    assert plan.speed == pytest.approx(0.125) and not plan.saturated and plan.reason == ""
    assert math.atan2(plan.gait.y_amplitude, plan.gait.x_amplitude) == pytest.approx(math.radians(30))
    assert plan.gait.omega == 30.0


def test_no_gait_at_or_beyond_the_first_lift_off():
    (fam,) = families(make_map({(30.0, 50, 0.0): KNEE}))
    assert fam.lifts_off_at == pytest.approx(250.0) and fam.force.max() == pytest.approx(200.0)  # 300 N: past it
    p = Planner(make_map({(30.0, 50, 0.0): KNEE}))
    assert p.reachable == (0.0, pytest.approx(0.6))
    plan = p.plan(1.0)
    assert plan.saturated and plan.gait.force == pytest.approx(200.0)
    assert "out of reach" in plan.reason and "[0.000, 0.600] m/s" in plan.reason


def test_backward_refused_with_the_reachable_range_when_the_map_has_no_backward_gait():
    p = Planner(make_map({(30.0, 30, 0.0): PROPORTIONAL}))
    plan = p.plan(-0.1)
    assert plan.saturated and plan.gait.is_stop
    assert "backward speed -0.100 m/s refused" in plan.reason
    assert "reachable range [0.000, 0.400] m/s" in plan.reason


def test_backward_gaits_are_planned_when_the_map_has_them():
    back = [(f, -f * 5e-4, False) for f in range(0, 450, 50)]
    p = Planner(make_map({(30.0, 30, 0.0): PROPORTIONAL, (20.0, 30, math.pi / 2): back}))
    assert p.reachable == (pytest.approx(-0.2), pytest.approx(0.4))
    plan = p.plan(-0.1)
    assert not plan.saturated and plan.gait.omega == 20.0 and plan.gait.force == pytest.approx(200.0)


def test_zero_is_the_stop_gait_of_the_drive_family():
    p = Planner(make_map({(30.0, 30, math.pi / 2): PROPORTIONAL}))
    stop = p.plan(0.0).gait
    assert stop.is_stop and stop.omega == 30.0 and stop.y_phase == pytest.approx(math.pi / 2)
    assert all(v == 0.0 for k, v in stop.parameters().items() if "amplitude" in k)


def test_drive_family_is_the_least_force_sensitive_one_with_headroom():
    # the knee family reaches more, but a friction shift of its knee changes its speed a lot
    p = Planner(make_map({(30.0, 30, 0.0): PROPORTIONAL, (24.0, 50, 0.0): KNEE}))
    assert p.forward.unit.omega == 30.0
    assert p.forward.elasticity(0.2) == pytest.approx(1.0, rel=0.05)
    # without enough headroom in the proportional one (top 0.2 < 1.5 x 0.2) the knee wins
    short = [(f, f * 1e-3, False) for f in range(0, 250, 50)]
    assert Planner(make_map({(30.0, 30, 0.0): short, (24.0, 50, 0.0): KNEE})).forward.unit.omega == 24.0


def test_a_map_without_walking_gaits_is_refused():
    with pytest.raises(ValueError, match="no gait that walks"):
        Planner(make_map({(30.0, 30, 0.0): [(0, 0.0, False), (50, 0.0, False), (100, 0.0, True)]}))


def test_gait_parameters_are_the_sims_names():
    g = Gait(3.0, 4.0, 25.0, 0.5, 1.5)
    assert g.force == 5.0 and g.period == pytest.approx(2 * math.pi / 25)
    assert g.parameters() == {"excitation.x.amplitude": 3.0, "excitation.y.amplitude": 4.0,
                              "excitation.x.omega": 25.0, "excitation.y.omega": 25.0,
                              "excitation.x.phase": 0.5, "excitation.y.phase": 1.5,
                              "excitation.x.offset": 0.0, "excitation.y.offset": 0.0}
