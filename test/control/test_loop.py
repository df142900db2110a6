"""The speed estimator over whole periods and the PI loop's rules (anti-windup, resets,
determinism), on synthetic odometry."""

import math

import pytest

from vibro_ros.control import Planner, SpeedEstimator, SpeedLoop
from vibro_ros.control.loop import RAMP_STEP
from test_planner import PROPORTIONAL, make_map

OMEGA = 30.0
T = 2 * math.pi / OMEGA


def odom(v, a=0.02, rate=100.0, until=3.0, t0=0.0):
    """Samples of a gait walking at v [m/s] with a swing of a [m] at OMEGA."""
    n = int(until * rate)
    return [(t0 + k / rate, v * (t0 + k / rate) + a * math.sin(OMEGA * (t0 + k / rate)))
            for k in range(1, n + 1)]


def test_mean_over_whole_periods_cancels_the_swing():
    est = SpeedEstimator(3 * T)
    for t, x in odom(0.1):
        est.add(t, x)
    assert est.speed() == pytest.approx(0.1, abs=1e-3)       # interpolation error only
    # over a window that is not a whole number of periods the swing leaks in
    assert abs(est.speed(2.5 * T) - 0.1) > 0.01


def test_estimator_waits_for_a_whole_window_and_restarts_when_time_goes_back():
    est = SpeedEstimator(1.0)
    for t, x in odom(0.1, until=0.9):
        est.add(t, x)
    assert est.speed() is None
    for t, x in odom(0.1, t0=0.9, until=0.2):
        est.add(t, x)
    assert est.speed() is not None
    est.add(0.05, 0.0)                  # the sim was reset: the clock went back
    assert est.speed() is None
    for t, x in odom(0.1, until=1.5):
        est.add(t, x)
    est.add(1.51, 0.0)                  # reset with the clock running on: the origin jumped
    assert est.speed() is None


def planner():
    return Planner(make_map({(OMEGA, 30, 0.0): PROPORTIONAL}))


def run(loop, robot_gain, target, until, t0=0.0, x0=0.0, rate=100.0):
    """The loop on a robot whose speed is robot_gain x the map's; returns the last plan, x."""
    x, plan = x0, loop.state.plan
    for k in range(1, int(until * rate) + 1):
        t = t0 + k / rate
        x += robot_gain * plan.speed / rate
        plan = loop.update(t, x, target)
    return plan, x


def test_integral_corrects_a_slower_robot_and_is_held_at_saturation():
    loop = SpeedLoop(planner())
    plan, x = run(loop, 0.8, 0.2, 20.0)
    assert loop.state.measured == pytest.approx(0.2, rel=0.02)
    assert plan.gait.force == pytest.approx(250.0, rel=0.03)      # 0.25 m/s on the map
    # a robot that can never reach the target: the request stops at the reachable maximum
    plan, _ = run(loop, 0.5, 0.39, 30.0, t0=20.0, x0=x)
    assert plan.saturated and loop.state.request == pytest.approx(0.4)
    assert loop.state.integral == pytest.approx(0.4 - 0.39)


def test_target_changes_scale_or_reset_the_integral_and_zero_stops_at_once():
    loop = SpeedLoop(planner())
    _, x = run(loop, 0.8, 0.2, 20.0)
    i = loop.state.integral
    assert i > 0.04
    loop.update(20.01, x, 0.1)
    assert loop.state.integral == pytest.approx(i / 2)
    plan = loop.update(20.02, x, 0.0)
    assert plan.gait.is_stop and loop.state.integral == 0.0


def test_the_loop_is_deterministic():
    a, b = SpeedLoop(planner()), SpeedLoop(planner())
    assert run(a, 0.9, 0.15, 5.0) == run(b, 0.9, 0.15, 5.0)
    assert a.state == b.state


def test_control_imports_no_ros():
    import subprocess
    import sys
    code = ("import sys, vibro_ros.control; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rosidl_runtime_py')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_force_changes_ramp_over_one_slow_period_and_a_stop_is_at_once():
    # the slow mode's sway after a force step hardly decays (leg 1 is undamped): the loop
    # ramps a change linearly over one slow period instead of stepping it
    import dataclasses
    slow = 0.6
    loop = SpeedLoop(Planner(dataclasses.replace(make_map({(OMEGA, 30, 0.0): PROPORTIONAL}),
                                                 slow_period=slow)), ki=0.0)
    forces = {}
    for k in range(1, 101):
        t = k / 100
        forces[round(t, 2)] = loop.update(t, 0.0, 0.2).gait.force
    # from the target change at 0.01 s: linear up to the planned 200 N one slow period later
    # (within a step of the staircase)
    stair = 200.0 * (RAMP_STEP * T + 0.01) / slow        # one step of the staircase [N]
    assert forces[0.01 + slow / 2] == pytest.approx(100.0, abs=stair)
    assert forces[0.01 + slow] >= 200.0 - stair and forces[1.0] == pytest.approx(200.0)
    ramp = [forces[round(k / 100, 2)] for k in range(1, 62)]
    assert ramp == sorted(ramp)
    # a staircase: a change at most every RAMP_STEP excitation periods (each is a call to the
    # sim), at least 5 of them over the slow period
    changes = [k / 100 for k in range(2, 62) if ramp[k - 1] != ramp[k - 2]]
    assert len(changes) >= 5
    assert min(b - a for a, b in zip(changes, changes[1:])) >= RAMP_STEP * T - 1e-9
    assert loop.update(1.01, 0.0, 0.0).gait.is_stop
