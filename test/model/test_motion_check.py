"""The large-motion check: a short run from rest that catches what the linearized verdict
cannot see."""

from __future__ import annotations

import math

import pytest

from vibro_ros.model.analysis import analyze
from vibro_ros.model.motion_check import large_motion_check, leg_stop_lengths, on_stop


def test_steep_leg_passes_the_verdict_but_not_the_large_motion_check(default_params):
    """phi10 = pi/3 with the default legs: the linearized verdict calls the rest state stable,
    but under the default excitation the body goes down within about 1.5 s (an independent
    check found it collapsing after 1.4 s)."""
    params = default_params.replace(phi10=math.pi / 3)
    assert analyze(params).verdict.ok
    check = large_motion_check(params)
    # The device's model never stops: the body lands on the floor (a state, not an error).
    assert check.outcome == "collapses", check
    assert 1.0 < check.time < 2.0, check
    assert check.y_min < -params.body_clearance   # it really went down (not a numerical hiccup)
    massless = large_motion_check(params.replace(foot_mass=0.0))
    assert not massless.ok and massless.outcome in ("collapses", "fails"), massless


def test_default_scenario_stays_up(default_params):
    check = large_motion_check(default_params)
    assert check.ok, check.message
    assert check.duration == pytest.approx(4.0)
    # The figures describe the default gait: forward, centimetre-scale heave, no flight.
    assert 0.1 < check.average_speed < 0.3
    assert -default_params.body_clearance < check.y_min < 0.0 < check.y_max < 0.05
    assert check.flight_share == 0.0 and check.stop_share == 0.0


def test_a_body_pushed_down_sinks_or_lands(default_params):
    """A constant downward offset larger than the weight the legs can carry within the
    clearance is not a state the robot stays near rest in."""
    params = default_params.with_excitation(y_offset=-1200.0)
    check = large_motion_check(params, duration=1.0)
    assert not check.ok and check.outcome in ("collapses", "sinks", "fails"), check


def test_stop_range_scales_with_the_legs(default_params):
    (lo1, hi1), (lo2, hi2) = leg_stop_lengths(default_params)
    assert lo2 == pytest.approx(default_params.stop_min_ratio * default_params.l_db0)
    assert hi2 == pytest.approx(default_params.stop_max_ratio * default_params.l_db0)
    assert lo1 < hi1
    assert not on_stop(default_params, (0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2)))
    assert on_stop(default_params, (0.99 * lo1, 0.5 * (lo2 + hi2)))
    assert not on_stop(default_params.replace(stop_stiffness=0.0), (0.99 * lo1, lo2))


@pytest.mark.parametrize("duration", [0.0, -1.0, math.nan, "2"])
def test_bad_duration_is_refused(default_params, duration):
    with pytest.raises(ValueError, match="duration"):
        large_motion_check(default_params, duration)
