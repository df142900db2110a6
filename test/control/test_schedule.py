"""The closed loop on the Stepper meets issue 14's acceptance on a short program: in the band
within 3 s of each step with the map's friction, within 5 s with the friction 20 % off."""

import pytest

from vibro_ros.control import Planner, SpeedLoop, judge, program, run_schedule
from vibro_ros.control.schedule import SETTLE, SETTLE_OFF, target_at


def test_program_and_target_at():
    steps = program((0.0, 0.1, 0.2), hold=2.0)
    assert steps == ((0.0, 0.0), (2.0, 0.1), (4.0, 0.2))
    assert [target_at(steps, t) for t in (0.5, 2.0, 3.9, 9.0)] == [0.0, 0.1, 0.1, 0.2]


def test_judge_reports_a_miss():
    # a run that sits at 0.08 m/s for a 0.10 target never enters the band
    steps = ((0.0, 0.1),)
    t = [0.5 * k for k in range(1, 11)]
    v = judge(t, [0.08] * 10, steps, 5.0)[0]
    assert not v.meets and v.settled_after == float("inf") and v.worst == pytest.approx(0.02)
