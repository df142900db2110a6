"""The rotor loop's twin (vibro_ros.control.twin): the history it keeps, the fit of friction
and incline to the loop's own run, the rotor speed it gives a step down, and the loop's
brake-then-hold around it, on the Stepper (config/unbalanced.yaml)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.control import Planner, SpeedLoop, judge, program, run_schedule
from vibro_ros.control.loop import BRAKE, BRAKE_MAX
from vibro_ros.control.schedule import ROTOR_HOLD, ROTOR_PROGRAM_SPEEDS, SETTLE_OFF, TOLERANCE
from vibro_ros.control.twin import (MAX_HISTORY, REST, RMS_TRUST, History, Recorder,
                                    rotor_speeds_for)
from rotor_cases import CASES

LOW = ROTOR_PROGRAM_SPEEDS[3]          # 0.05 m/s: the step down into the fold
STEPS = program(ROTOR_PROGRAM_SPEEDS, ROTOR_HOLD)
END = len(STEPS) * ROTOR_HOLD


# the robots of rotor_cases the twin can replay, and what it should find there
TRUTH = {"friction -20 %": (0.8, 0.0), "friction +20 %": (1.2, 0.0),
         "incline +5 deg": (1.0, math.radians(5.0))}


def test_the_history_starts_at_rest_and_ends_past_its_horizon():
    rec = Recorder()
    rec.add(0.0, 5.0, 0.0)
    rec.add(0.5 * REST, 5.0, 0.0)
    assert rec.history() is None                     # not at rest long enough yet
    for k in range(1, 101):                          # at rest, then 1 s of commands
        t = REST + 0.01 * k
        rec.add(t, 5.0 + (0.0 if k <= 50 else 0.001 * (k - 50)), 0.0 if k <= 50 else 20.0)
    h = rec.history()
    assert isinstance(h, History)
    # t and x from the last sample at rest; the command from its first sample on
    assert h.t[0] == pytest.approx(0.01) and h.x[0] == pytest.approx(0.001)
    assert list(h.speeds) == [20.0] and h.since[0] == pytest.approx(0.01)
    assert h.duration == pytest.approx(0.5)
    rec.add(REST + 1.0 + MAX_HISTORY, 9.0, 20.0)     # longer than a fit replays
    assert rec.history() is None
    rec.add(REST + 2.0 + MAX_HISTORY, 9.0, 0.0)      # at rest again: a new history
    rec.add(2 * REST + 2.0 + MAX_HISTORY, 9.0, 0.0)
    rec.add(2 * REST + 2.1 + MAX_HISTORY, 9.0, 10.0)
    assert rec.history().duration == pytest.approx(0.1)


@pytest.mark.parametrize("name", list(TRUTH))
def test_the_twin_recovers_friction_and_incline_from_the_loops_run(rotor_runs, name):
    (t, target, omega, fit), = rotor_runs[name].twin       # one question: at the step down
    assert t == pytest.approx(3 * ROTOR_HOLD, abs=0.02) and target == LOW
    k, incline = TRUTH[name]
    # noise-free travel of the model itself: the fit lands on the truth (achieved: < 1e-4
    # and < 0.01 deg); tolerances with a margin of 10
    assert fit.ok and fit.friction_scale == pytest.approx(k, abs=1e-3)
    assert math.degrees(fit.incline - incline) == pytest.approx(0.0, abs=0.1)
    assert fit.rms < 1e-4                            # [m]


def test_the_twins_rotor_speed_is_inside_the_band(rotor_runs, rotor_params):
    robot = CASES["incline +5 deg"](rotor_params)
    (_, _, omega, _), = rotor_runs["incline +5 deg"].twin
    edges = rotor_speeds_for(robot, [(1 - TOLERANCE) * LOW, (1 + TOLERANCE) * LOW],
                             [0.95 * omega] * 2, [1.05 * omega] * 2)
    assert edges[0] < omega < edges[1]


@pytest.mark.parametrize("name", list(TRUTH))
def test_a_step_down_brakes_then_holds_and_meets_the_limit(rotor_runs, name):
    run = rotor_runs[name]
    v = judge(run.t, run.measured, STEPS, END, limit=SETTLE_OFF)[3]
    assert v.target == LOW and v.meets, v
    (t_ask, _, omega, _), = run.twin
    step = (run.t > t_ask) & (run.t < t_ask + ROTOR_HOLD)
    commanded = run.rotor_speed[step]
    # the brake: ramped down to BRAKE less force than the twin's rotor speed needs, then
    # that rotor speed held at once (the loop's PI moves it by less than the band afterwards)
    brake = omega * math.sqrt(1.0 - BRAKE)
    reached = int(np.argmax(commanded <= brake + 1e-6))
    assert commanded[reached] == pytest.approx(brake, abs=1e-3)
    hold = reached + int(np.argmax(commanded[reached:] > brake + 0.05))
    assert 0.3 < run.t[step][hold] - t_ask < BRAKE_MAX
    assert np.abs(commanded[hold:] - omega).max() < 0.03


def test_without_a_rest_or_on_a_step_up_the_loop_asks_nothing(rotor_params, rotor_map):
    loop = SpeedLoop(Planner(rotor_map), twin=rotor_params)
    # a step down whose history did not start at rest (the loop saw no REST s of stop)
    for k in range(1, 300):
        loop.update(0.01 * k, 0.0005 * k, 0.15 if k < 200 else LOW)
        assert loop.take_twin_request() is None and not loop.braking
    # without a twin the loop never asks
    plain = SpeedLoop(Planner(rotor_map))
    assert plain.twin is None


def test_an_answer_for_another_target_is_ignored(rotor_params, rotor_map):
    loop = SpeedLoop(Planner(rotor_map), twin=rotor_params)
    t = 0.0
    for _ in range(int(REST / 0.01) + 5):          # at rest
        t += 0.01
        loop.update(t, 0.0, 0.0)
    x = 0.0
    for target in (0.15, LOW):
        for _ in range(100):                       # walking at 0.15 m/s throughout
            t, x = t + 0.01, x + 0.0015
            loop.update(t, x, target)
    request = loop.take_twin_request()
    assert request is not None and request.target == LOW and loop.braking
    assert loop.take_twin_request() is None          # asked once
    before = loop.state.plan.gait.omega
    loop.answer_twin(0.10, 30.0)                     # not this step's: nothing changes
    t, x = t + 0.01, x + 0.0015
    assert loop.update(t, x, LOW).gait.omega == pytest.approx(before)
    loop.answer_twin(LOW, 24.0)                      # this step's: the brake is below it
    for _ in range(100):                             # (still at 0.15 m/s: still braking)
        t, x = t + 0.01, x + 0.0015
        omega = loop.update(t, x, LOW).gait.omega
    assert loop.braking and omega == pytest.approx(24.0 * math.sqrt(1.0 - BRAKE), rel=1e-9)


def test_a_twin_that_does_not_explain_the_run_is_not_used(rotor_runs):
    # +20 % friction from 1.0 m on: the run so far crossed into it, the twin's uniform ground
    # cannot replay it, so the step goes on with the correction carried from 0.15 m/s
    run = rotor_runs["zone"]
    (_, target, omega, fit), = run.twin
    assert omega is None and fit.rms > RMS_TRUST
    v = judge(run.t, run.measured, STEPS, END, limit=SETTLE_OFF)[3]
    assert v.meets, v
