"""The rotor loop's twin (vibro_ros.control.twin): the history it keeps, the fit of friction
and incline to the loop's own run, the rotor speed it gives a step down, and the loop's
brake-then-hold around it, on the Stepper (config/unbalanced.yaml)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.control import Planner, SpeedLoop, judge, program, run_schedule
from vibro_ros.control import schedule
from vibro_ros.control.loop import BRAKE, BRAKE_MAX
from vibro_ros.control.schedule import ROTOR_HOLD, ROTOR_PROGRAM_SPEEDS, SETTLE_OFF, TOLERANCE
from vibro_ros.control.twin import (MAX_HISTORY, REST, RMS_TRUST, History, Recorder,
                                    TwinRequest, answer, fit_twin, rotor_speeds_for)
from rotor_cases import CASES, ZONES, friction, zones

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
    (t, request, omega, fit), = rotor_runs[name].twin      # one question: at the step down
    assert t == pytest.approx(3 * ROTOR_HOLD, abs=0.02) and request.target == LOW
    assert fit.patch is None                         # uniform ground explains the run
    k, incline = TRUTH[name]
    # noise-free travel of the model itself, replayed at the fit's 5 ms period (the plant
    # runs at 1 ms): the fit lands within 2.4e-3 of the friction scale and 0.03 deg of the
    # incline (achieved); tolerances with a margin of 2.5
    assert fit.ok and fit.friction_scale == pytest.approx(k, abs=6e-3)
    assert math.degrees(fit.incline - incline) == pytest.approx(0.0, abs=0.08)
    assert fit.rms < 1e-4                            # [m]


def test_the_twins_rotor_speed_is_inside_the_band(rotor_runs, rotor_params):
    robot = CASES["incline +5 deg"](rotor_params)
    (_, _, omega, _), = rotor_runs["incline +5 deg"].twin
    edges = rotor_speeds_for(robot, [(1 - TOLERANCE) * LOW, (1 + TOLERANCE) * LOW],
                             [0.95 * omega] * 2, [1.05 * omega] * 2)
    assert edges[0] < omega < edges[1]


@pytest.mark.parametrize("name", [*TRUTH, *ZONES])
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


@pytest.mark.parametrize("name", ["zone crossed", "incline +5 deg"])
def test_a_late_answer_brakes_again_and_still_meets_the_limit(rotor_params, rotor_map, name):
    # over ROS the fit takes 1 .. 3 s of wall time (docs/speed_control.md's bench): here the
    # answer comes 2.5 s after the question, when the brake on the carried estimate has
    # nearly run out; the brake counts again from the answer, below the twin's rotor speed
    delay = 2.5
    run = run_schedule(CASES[name](rotor_params), SpeedLoop(Planner(rotor_map),
                                                            twin=rotor_params),
                       STEPS, END, position="x", twin_delay=delay)
    (t_ask, _, omega, _), = run.twin
    after = (run.t >= t_ask + delay) & (run.t < t_ask + delay + BRAKE_MAX)
    assert run.rotor_speed[after].min() == pytest.approx(omega * math.sqrt(1.0 - BRAKE),
                                                         abs=1e-3)
    v = judge(run.t, run.measured, STEPS, END, limit=SETTLE_OFF)[3]
    assert v.meets, v                 # achieved: in the band after 4.4 s and 4.0 s


def test_other_target_changes_ask_for_a_fit_only_which_the_question_starts_from(
        rotor_params, rotor_map, monkeypatch):
    loop = SpeedLoop(Planner(rotor_map), twin=rotor_params)
    robot = CASES["zone crossed"](rotor_params)
    asked = []

    def spy(base, request, prior=None):
        asked.append((request.target, prior is not None))
        return answer(base, request, prior)

    monkeypatch.setattr(schedule, "answer", spy)
    run = run_schedule(robot, loop, STEPS, END, position="x")
    # 0.10 -> 0.15 m/s: a fit only; 0.15 -> 0.05: the question, from it; -> 0: a fit only
    assert asked == [(None, False), (LOW, True), (None, True)]
    (_, request, omega, fit), = run.twin
    alone, fresh = answer(rotor_params, request)             # the same question, no prior
    assert fresh.explains and fit.explains
    # the prior spares the profile over the incline and the first half of the zone search
    # (achieved: 197 replays against 279)
    assert fit.evaluations < 0.8 * fresh.evaluations
    assert omega == pytest.approx(alone, abs=0.005)         # the band is 0.03 rad/s wide


def test_a_prior_of_another_run_is_not_used(rotor_runs, rotor_params):
    (_, request, _, fit), = rotor_runs["friction -20 %"].twin
    (_, other, _, _), = rotor_runs["incline +5 deg"].twin
    assert fit.continued_by(request.history)
    assert not fit.continued_by(other.history)               # another run since rest
    head = request.history.head(400)
    assert not fit.continued_by(head)                        # shorter than the fit's run


def test_without_a_rest_the_loop_asks_nothing(rotor_params, rotor_map):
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


@pytest.mark.parametrize("name", list(ZONES))
def test_the_twin_finds_the_friction_zone_the_run_crossed(rotor_runs, rotor_params, name):
    lo, hi, factor = ZONES[name]
    (_, request, omega, fit), = rotor_runs[name].twin
    assert fit.explains and fit.patch is not None
    # noise-free, achieved: the edges to 0.3 mm (the travel's residual is rough on a smaller
    # scale: the feet cross an edge in one phase of their cycle or another), the factor to
    # 1.5e-3, friction scale and incline to 3e-3 and 0.05 deg; tolerances about 5 times that
    assert fit.patch.x_min == pytest.approx(lo, abs=2e-3)
    assert fit.patch.factor == pytest.approx(factor, abs=7e-3)
    assert fit.friction_scale == pytest.approx(1.0, abs=1.5e-2)
    assert math.degrees(fit.incline) == pytest.approx(0.0, abs=0.25)
    end = request.history.x[-1]
    if hi < end:                                     # left: the exit found too
        assert fit.patch.x_max == pytest.approx(hi, abs=2e-3)
    else:                                            # still in it: its end lies ahead
        assert fit.patch.x_max > end
    # the rotor speed is the one for the ground under the robot now, inside the band's edges
    robot = friction(rotor_params, factor if hi > end else 1.0)
    edges = rotor_speeds_for(robot, [(1 - TOLERANCE) * LOW, (1 + TOLERANCE) * LOW],
                             [0.95 * omega] * 2, [1.05 * omega] * 2)
    assert edges[0] < omega < edges[1]


@pytest.mark.parametrize("lag", [0.0, 0.01])
def test_with_the_tracked_poses_noise_the_zone_is_found_as_well(rotor_runs, rotor_params, lag):
    # the tracked pose: 0.5 mm white noise on the travel (seeded); over ROS the bench's
    # uniform twins fit it to ~1.1 mm, as positions 10 ms behind the replayed commands do
    (_, request, omega, _), = rotor_runs["zone crossed"].twin
    h = request.history
    x = np.interp(h.t - lag, h.t, h.x) + 5e-4 * np.random.default_rng(7).standard_normal(len(h.x))
    noisy = History(h.t, x, h.since, h.speeds)
    prior = fit_twin(rotor_params, noisy.head(int(ROTOR_HOLD / 0.01) - 1))  # at 0.10 -> 0.15
    got, fit = answer(rotor_params, TwinRequest(LOW, noisy, request.guess), prior)
    lo, hi, factor = ZONES["zone crossed"]
    # down to the noise, or to the lag's ~1.1 mm (achieved 0.49 and 1.12 mm)
    assert fit.rms == pytest.approx(5e-4 if lag == 0.0 else 1.1e-3, rel=0.2)
    # achieved: the edges within 2.5 mm, the rotor speed within 0.003 rad/s of the
    # noise-free run's
    assert fit.patch.x_min == pytest.approx(lo, abs=1e-2)
    assert fit.patch.x_max == pytest.approx(hi, abs=1e-2)
    assert fit.patch.factor == pytest.approx(factor, abs=1e-2)
    assert got == pytest.approx(omega, abs=0.01)     # the band is 0.034 rad/s wide


def test_a_twin_that_does_not_explain_the_run_is_not_used(rotor_params, rotor_map):
    # two zones crossed (+20 %, then -20 %): the twin's one zone cannot replay the run, so
    # the step goes on with the correction carried, as the loop without a twin runs it
    robot = zones(rotor_params, (0.9, 1.2, 1.2), (1.4, 1.7, 0.8))
    runs = [run_schedule(robot, SpeedLoop(Planner(rotor_map), twin=twin), STEPS, END,
                         position="x") for twin in (rotor_params, None)]
    (_, _, omega, fit), = runs[0].twin
    assert omega is None and fit.rms > RMS_TRUST
    assert not runs[1].twin
    # the same rotor commands but for the brake's first sample, which the shaper had begun
    # ramping into when the (here instant) refusal came: achieved 0.0023 rad/s, a tenth of
    # the band's width at 0.05 m/s
    assert np.abs(runs[0].rotor_speed - runs[1].rotor_speed).max() < 0.01
    v = judge(runs[0].t, runs[0].measured, STEPS, END, limit=SETTLE_OFF)[3]
    w = judge(runs[1].t, runs[1].measured, STEPS, END, limit=SETTLE_OFF)[3]
    # and the step's worst speed error as without a twin (achieved 0.03 mm/s; margin 10)
    assert v.worst == pytest.approx(w.worst, abs=3e-4)          # [m/s]
