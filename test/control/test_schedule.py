"""The closed loop on the Stepper meets the speed controller's acceptance on a short program: in the band
within 3 s of each step with the map's friction, within 5 s with the friction 20 % off (the
speed measured on the feet, as the map's mean_speed)."""

import math

import numpy as np
import pytest

from vibro_ros.control import Planner, SpeedLoop, judge, program, run_schedule
from vibro_ros.control.schedule import SETTLE, SETTLE_OFF, step_of, target_at


def test_program_and_target_at():
    steps = program((0.0, 0.1, 0.2), hold=2.0)
    assert steps == ((0.0, 0.0), (2.0, 0.1), (4.0, 0.2))
    assert [target_at(steps, t) for t in (0.5, 2.0, 3.9, 9.0)] == [0.0, 0.1, 0.1, 0.2]


def _closed_loop(params, drive_map, friction, speeds, hold, position="feet_x"):
    sim = params.replace(mu_s=params.mu_s * friction, mu_k=params.mu_k * friction)
    steps = program(speeds, hold=hold)
    run = run_schedule(sim, SpeedLoop(Planner(drive_map)), steps, hold * len(steps),
                       position=position)
    assert run.failure == "" and run.lifted_off == 0
    return run, steps


@pytest.mark.parametrize("friction,limit,hold", [(1.0, SETTLE, 4.0), (1.2, SETTLE_OFF, 5.5),
                                                 (0.8, SETTLE_OFF, 5.5)])
def test_closed_loop_meets_the_acceptance_program(default_params, drive_map, friction, limit,
                                                  hold):
    run, steps = _closed_loop(default_params, drive_map, friction, (0.0, 0.10, 0.20, 0.05, 0.0),
                              hold)
    verdicts = judge(run.t, run.measured, steps, run.t[-1], limit=limit)
    late = [(v.target, v.settled_after, v.worst) for v in verdicts if not v.meets]
    assert not late, f"steps not in the +-10 % band within {limit} s: {late}"
    assert run.force[-1] == 0.0 and not run.saturated.any()


def test_judge_reports_a_miss_and_a_step_too_short_to_tell():
    # a run that sits at 0.08 m/s for a 0.10 target never enters the band
    steps = ((0.0, 0.1),)
    t = [0.5 * k for k in range(1, 11)]
    v = judge(t, [0.08] * 10, steps, 5.0)[0]
    assert not v.meets and v.settled_after == float("inf") and v.worst == pytest.approx(0.02)
    # in the band at once, but the step ends before the 3 s limit: not shown
    v = judge(t[:4], [0.1] * 4, steps, 2.0)[0]
    assert v.settled_after == 0.0 and not v.meets


def test_odom_body_position_can_drive_the_loop_too(default_params, drive_map):
    run, steps = _closed_loop(default_params, drive_map, 1.0, (0.0, 0.20), 4.0, position="x")
    assert judge(run.t, run.measured, steps, run.t[-1])[1].meets


def test_a_sample_at_a_steps_start_counts_to_the_step_before_as_judge_counts_it():
    # the benches pick each sample's speed window by its step: the sample at a step's
    # start still shows the motion before it, so it takes the window of the step before
    steps = program((0.0, 0.10, 0.05), 1.0)
    t = np.array([0.5, 1.0, 1.01, 2.0, 2.01])
    assert list(step_of(steps, t)) == [0, 0, 1, 1, 2]
    # judge counts the same way: a miss at t = 2.0 is the 0.10 m/s step's, not the next's
    measured = np.array([0.0, 0.0, 0.10, 0.0, 0.05])
    verdicts = judge(t, measured, steps, 3.0, limit=0.5)
    assert math.isinf(verdicts[1].settled_after) and verdicts[2].settled_after == 0.0
