"""The real-time stepper: exact rest, analytic cases, the friction law, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.model.analysis import analyze
from vibro_ros.model.params import Excitation, Params
from vibro_ros.model.simulate import simulate, summarize
from vibro_ros.model.state import Mode
from vibro_ros.model.kernel import illinois_trial, illinois_update
from vibro_ros.model.layout import ROOT_ITERATIONS
from vibro_ros.model.stepper import EVENT_TOLERANCE, Stepper

QUIET = Excitation()  # no built-in excitation


def test_rest_is_exact_for_ten_seconds(default_params):
    stepper = Stepper(default_params.replace(excitation=QUIET))
    for _ in range(10_000):
        s = stepper.step()
    assert (s.x, s.y, s.vx, s.vy, s.feet_x, s.feet_vx) == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    assert s.mode is Mode.STICK and s.t == pytest.approx(10.0)
    weight = (default_params.m1 + default_params.foot_mass) * default_params.g
    assert s.normal_force == pytest.approx(weight) and s.friction_force == 0.0


def test_horizontal_push_below_the_limit_never_slips(default_params):
    """A push ramped slowly to 90 % of mu_s*N and held: the feet never move."""
    p = default_params.replace(excitation=QUIET)
    stepper = Stepper(p)
    limit = p.mu_s * (p.m1 + p.foot_mass) * p.g
    for i in range(8000):
        push = 0.9 * limit * min(i / 5000.0, 1.0)
        s = stepper.step((push, 0.0))
        assert s.mode is Mode.STICK and s.feet_x == 0.0 and s.feet_vx == 0.0
    # Measured 0.9023 (the suspension still rings a little after the ramp): margin 2x.
    assert s.friction_utilization == pytest.approx(0.9, abs=0.005)
    assert s.x > 0.0  # the legs deflect forward under the push


def test_horizontal_push_above_the_limit_slides_at_the_closed_form_rate():
    """Constant push F > mu_s*m*g: once the suspension's transient has decayed the robot
    (body and feet, m = m1 + m_f) slides with a = (F - mu_k*m*g)/m and the feet carry
    |T| = mu_k*N."""
    p = Params(c1=400.0, c2=400.0, excitation=QUIET)
    mass = p.m1 + p.foot_mass
    force = 1.5 * p.mu_s * mass * p.g
    stepper = Stepper(p)
    states = [stepper.step((force, 0.0)) for _ in range(6000)]
    late = states[4000:]
    assert all(s.mode is Mode.SLIP_FORWARD for s in late)
    accel = (late[-1].vx - late[0].vx) / (late[-1].t - late[0].t)
    expected = (force - p.mu_k * mass * p.g) / mass
    # Measured (massless feet): acceleration 2.1e-6 off the closed form, feet and body speeds
    # 1.7e-8 apart (the decaying transient); bounds about 5x those.
    assert accel == pytest.approx(expected, rel=1e-5)
    assert late[-1].feet_vx == pytest.approx(late[-1].vx, rel=1e-7)


def test_small_vertical_oscillation_at_the_predicted_natural_frequency():
    """Symmetric legs decouple the vertical mode; a small vertical offset rings at its
    damped natural frequency (analysis): measured 1.0e-8 apart, checked to 1e-7."""
    # Light damping; feet with mass, so that the (unused) slip law stays resolvable at 1 ms.
    p = Params(k1=3e4, k2=3e4, c1=1.0, c2=1.0, phi10=math.pi / 4, phi20=math.pi / 4, foot_mass=1.0,
               excitation=QUIET)
    vertical = max(analyze(p).modes, key=lambda m: abs(m.direction[1]))
    assert abs(vertical.direction[0]) < 1e-9
    stepper = Stepper(p)
    stepper.reset(y=1e-5)
    ys = np.array([stepper.step().y for _ in range(3000)])
    t = np.arange(1, 3001) * 1e-3
    up = np.nonzero((ys[:-1] < 0) & (ys[1:] >= 0))[0]
    # Linear interpolation of the upward zero crossings.
    crossings = t[up] - ys[up] * (t[up + 1] - t[up]) / (ys[up + 1] - ys[up])
    period = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    assert 2 * math.pi / period == pytest.approx(vertical.damped_omega, rel=1e-7)
    assert len(crossings) > 10


@pytest.mark.parametrize("scenario", ["default", "backward", "hopping", "hopping_massive"])
def test_friction_law_holds_at_every_step(default_params, scenario):
    p = {
        "default": default_params,
        "backward": default_params.with_excitation(x_offset=-120.0),
        "hopping": default_params.with_excitation(y_amplitude=250.0),
        "hopping_massive": default_params.with_excitation(y_amplitude=250.0).replace(foot_mass=1.0),
    }[scenario]
    stepper = Stepper(p)
    seen = set()
    for _ in range(3000):
        s = stepper.step()
        seen.add(s.mode)
        assert all(map(math.isfinite, (s.x, s.y, s.vx, s.vy, s.normal_force, s.friction_force)))
        N, T = s.normal_force, s.friction_force
        if s.mode is Mode.STICK:
            assert s.feet_vx == 0.0
            assert abs(T) <= p.mu_s * N * (1 + 1e-9) and N > 0
        elif s.mode is Mode.FLIGHT:
            assert N == 0.0 and T == 0.0
        else:
            assert abs(T) == pytest.approx(p.mu_k * N, rel=1e-12, abs=1e-9)
            direction = 1.0 if s.mode is Mode.SLIP_FORWARD else -1.0
            assert direction * s.feet_vx >= 0.0 and -direction * T >= -1e-9
    if scenario.startswith("hopping"):
        assert Mode.FLIGHT in seen
    if scenario == "backward":
        assert Mode.SLIP_BACKWARD in seen


def test_default_scenario_walks_forward_in_contact(default_run):
    summary = summarize(default_run)
    assert np.all(np.isfinite(default_run.data))
    assert summary.average_speed > 0.1
    assert summary.mode_share["FLIGHT"] == 0.0 and not summary.detached
    assert summary.mode_share["STICK"] > 0.3 and summary.mode_share["SLIP_FORWARD"] > 0.2


def test_reset_returns_to_rest_and_runs_identically(default_params):
    """The same inputs give the same bits: after reset() and on a fresh Stepper alike."""
    stepper = Stepper(default_params)
    first = stepper.advance(500, (3.0, -2.0)).data
    stepper.reset()
    assert stepper.state.x == 0.0 and stepper.time == 0.0
    again = stepper.advance(500, (3.0, -2.0)).data
    fresh = Stepper(default_params).advance(500, (3.0, -2.0)).data
    assert first.tobytes() == again.tobytes() == fresh.tobytes()


def test_hybrid_state_vector_is_the_state_and_read_only(default_params):
    """Stepper.s: the layout slots (x, y, vx, vy, feet x, z, vx, vz, ...) of the State it gave."""
    stepper = Stepper(default_params)
    s = stepper.step()
    assert tuple(stepper.s[:8]) == (s.x, s.y, s.vx, s.vy, s.feet_x, s.feet_z, s.feet_vx, s.feet_vz)
    with pytest.raises(ValueError, match="read-only"):
        stepper.s[0] = 1.0


def test_switch_is_located_to_the_event_tolerance():
    """The kernel's Illinois steps (the code its find_switch runs) bracket a root to the
    tolerance, ending just past it."""
    g = lambda t: math.cos(40.0 * t) - 0.3  # noqa: E731
    root = math.acos(0.3) / 40.0
    lo, hi, g_lo, g_hi, side = 0.0, 0.05, g(0.0), g(0.05), 0
    for _ in range(ROOT_ITERATIONS):
        if hi - lo <= EVENT_TOLERANCE:
            break
        mid = illinois_trial(lo, hi, g_lo, g_hi, EVENT_TOLERANCE)
        lo, hi, g_lo, g_hi, side = illinois_update(lo, hi, g_lo, g_hi, side, mid, g(mid))
    assert g(hi) <= 0.0 and 0.0 <= hi - root <= EVENT_TOLERANCE


def test_events_match_the_reference(massless_params, default_reference):
    """The stepper makes the reference's mode switches, in the same order, each in the
    period that contains the reference's switch instant. (The stepper reports a switch at the
    end of that period; that it locates the instant inside the period to EVENT_TOLERANCE is
    test_switch_is_located_to_the_event_tolerance. The reference's switches here lie at
    least 20 us from a period boundary, so the period is unambiguous.)"""
    stepper = Stepper(massless_params)
    switches = []
    for _ in range(4000):
        before = stepper.mode
        s = stepper.step()
        if s.mode is not before:
            switches.append((s.t, before, s.mode))
    ref = [(e.t, e.before, e.after) for e in default_reference.events]
    assert len(ref) >= 30  # measured 38: the test sees many switches
    assert [(b, a) for _, b, a in switches] == [(b, a) for _, b, a in ref]
    for (t_step, _, _), (t_ref, _, _) in zip(switches, ref):
        assert t_step - 1e-3 < t_ref <= t_step


def test_excitation_can_change_between_steps(default_params):
    stepper = Stepper(default_params)
    stepper.step()
    stepper.set_excitation(QUIET)
    s = stepper.step()
    assert s.applied_force == (0.0, 0.0)
    with pytest.raises(TypeError):
        stepper.set_excitation({"x": 1})


def test_bad_period_is_refused(default_params):
    with pytest.raises(ValueError, match="period"):
        Stepper(default_params, period=0.0)


def test_equal_friction_coefficients_never_slip_the_wrong_way(default_params):
    """mu_s == mu_k puts the stop and re-slip switches exactly on the friction limit (a
    switching function starting at 0): the slip direction must still agree with the feet."""
    p = default_params.with_excitation(x_omega=20.0, y_omega=20.0).replace(
        mu_s=0.5, mu_k=0.5, foot_mass=0.9)
    stepper = Stepper(p)
    for _ in range(8000):
        s = stepper.step()
        if s.mode in (Mode.SLIP_FORWARD, Mode.SLIP_BACKWARD):
            direction = 1.0 if s.mode is Mode.SLIP_FORWARD else -1.0
            assert direction * s.feet_vx >= 0.0, s
        if s.mode is Mode.STICK:
            assert abs(s.friction_force) <= p.mu_s * s.normal_force * (1 + 1e-9)


def test_a_period_too_long_for_the_fastest_dynamics_is_refused(massless_params):
    from vibro_ros.exceptions import WellPosednessError
    light = massless_params.replace(c1=1.0, c2=1.0)
    with pytest.raises(WellPosednessError, match=r"period 0.001 s is too long.*massless feet sliding"):
        Stepper(light)
    Stepper(light, period=5e-5)  # a short enough period resolves it


def test_a_failed_step_leaves_the_last_completed_state(paper_params):
    """A SimulationError inside a period changes nothing: the time and the hybrid state stay
    those of the last completed period, so trying again fails the same way at the same time."""
    from vibro_ros.exceptions import SimulationError
    stepper = Stepper(paper_params.replace(allow_unstable=True))
    with pytest.raises(SimulationError) as first:
        for _ in range(2000):
            stepper.step()
    t_failed, last = stepper.time, stepper.state
    with pytest.raises(SimulationError) as again:
        stepper.step()
    assert str(again.value) == str(first.value)
    assert stepper.time == t_failed == last.t and stepper.state is last


@pytest.mark.parametrize("bad", [0.0, -1e-10, 2e-9, float("nan"), "1e-10"])
def test_an_event_tolerance_outside_its_range_is_refused(default_params, bad):
    with pytest.raises(ValueError, match="event_tolerance"):
        Stepper(default_params, 1e-3, event_tolerance=bad)


def test_a_tighter_event_tolerance_moves_a_switching_run_by_less_than_it_allows(default_params):
    """Switch instants bracketed to 1e-13 s instead of 1e-10 s: the same modes, positions
    within what 1e-10 s at the body's speed can move them (a few switches, 1e-9 m margin)."""
    p = default_params.with_excitation(y_amplitude=400.0)   # flight: touchdowns and lift-offs
    runs = [Stepper(p, 1e-3, event_tolerance=tol).advance(500) for tol in (1e-10, 1e-13)]
    assert (runs[0]["mode"] == runs[1]["mode"]).all()
    assert runs[0]["events"].sum() > 5
    assert np.abs(runs[0]["x"] - runs[1]["x"]).max() < 1e-9
