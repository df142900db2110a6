"""The ground: on an incline the robot at rest slides exactly where the static balance says,
a friction zone's coefficients apply from its edge on, bad ground values are refused, and
the energy ledger audits the change from the initial state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.geometry import rest_geometry
from vibro_ros.model.ground import FrictionZone, Ground
from vibro_ros.model.params import Params, params_from_flat
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.state import Mode
from vibro_ros.model.stepper import Stepper

QUIET = dict(x_amplitude=0.0, y_amplitude=0.0)


def _static_slide_angle(p: Params) -> float:
    """Independent static calculation: the robot at rest (body and feet, the body's bottom
    clear of the floor) on a slope alpha is held by the feet alone, which carry the whole
    weight (m1 + mf)*g: normal (m1 + mf)*g*cos(alpha), along the slope (m1 + mf)*g*sin(alpha).
    Friction holds while the second is at most mu_s times the first: tan(alpha) <= mu_s."""
    hinge = p.l_db0 * math.sin(p.phi10)
    assert p.body_clearance < hinge   # the body's bottom is clear at rest: the feet carry all
    return math.atan(p.mu_s)


@pytest.mark.parametrize("foot_mass", [1.0, 0.0])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_on_an_incline_the_robot_at_rest_slides_where_the_static_balance_says(foot_mass, sign):
    base = Params(foot_mass=foot_mass).with_excitation(**QUIET)
    limit = _static_slide_angle(base)
    below = Stepper(base.replace(ground=Ground(incline=sign * limit * (1 - 1e-6))))
    chunk = below.advance(500)
    assert chunk.outcome.ok
    assert (chunk["mode"] == Mode.STICK).all() and (chunk["feet_x"] == 0.0).all()
    assert chunk["friction_utilization"][-1] == pytest.approx(1 - 1e-6, abs=1e-6)
    above = Stepper(base.replace(ground=Ground(incline=sign * limit * (1 + 1e-6))))
    chunk = above.advance(500)
    assert chunk.outcome.ok
    downhill = Mode.SLIP_BACKWARD if sign > 0 else Mode.SLIP_FORWARD
    assert chunk["mode"][0] == downhill
    assert -sign * chunk["feet_x"][-1] > 0.0   # it slid down the slope


def test_the_preloads_carry_both_components_of_the_weight_on_an_incline():
    p = Params(ground=Ground(incline=0.2))
    geo = rest_geometry(p)
    fx = geo.p1 * geo.e1[0] + geo.p2 * geo.e2[0]
    fy = geo.p1 * geo.e1[1] + geo.p2 * geo.e2[1]
    assert fx == pytest.approx(p.m1 * p.g * math.sin(0.2), rel=1e-12)
    assert fy == pytest.approx(p.m1 * p.g * math.cos(0.2), rel=1e-12)


def test_walking_uphill_is_slower_and_the_energy_audit_closes():
    flat = Stepper(Params()).advance(3000)
    up = Stepper(Params(ground=Ground(incline=math.radians(5)))).advance(3000)
    assert up.outcome.ok
    assert 0.0 < up["x"][-1] < flat["x"][-1]
    last = Stepper(Params(ground=Ground(incline=math.radians(5))))
    last.advance(3000)
    assert last.state.energy.relative_residual() < 1e-5


ZONE = FrictionZone(0.15, 0.35, 0.15, 0.1)


def test_a_friction_zone_changes_the_gait_from_its_edge_on():
    """Walking through a slippery stretch: the walk is the plain ground's bit for bit until the
    feet reach the zone's edge and departs from it in that period; at every period end with
    the feet sliding, the friction is mu_k times the normal force of the ground the feet's x
    is on (the zone's inside it, the scenario's outside); crossing the zone takes longer."""
    plain, p = Params(), Params(ground=Ground(zones=(ZONE,)))
    chunk = Stepper(p).advance(5000)
    ref = Stepper(plain).advance(5000)
    assert chunk.outcome.ok
    edge = int(np.argmax(ref["feet_x"] >= ZONE.x_min))
    np.testing.assert_array_equal(chunk.data[:edge], ref.data[:edge])
    assert chunk["x"][edge] != ref["x"][edge]
    xf, mode = chunk["feet_x"], chunk["mode"]
    sliding = (mode == Mode.SLIP_FORWARD) | (mode == Mode.SLIP_BACKWARD)
    inside = (xf >= ZONE.x_min) & (xf < ZONE.x_max)
    ratio = np.abs(chunk["friction_force"] / chunk["normal_force"])
    assert (sliding & inside).sum() > 50 and (sliding & ~inside).sum() > 50
    np.testing.assert_allclose(ratio[sliding & inside], ZONE.mu_k, rtol=1e-12)
    np.testing.assert_allclose(ratio[sliding & ~inside], plain.mu_k, rtol=1e-12)
    # Time to cross the zone against the same stretch of plain ground.
    def crossing(c):
        t = c["t"]
        return t[np.argmax(c["feet_x"] >= ZONE.x_max)] - t[np.argmax(c["feet_x"] >= ZONE.x_min)]
    assert crossing(chunk) > 1.3 * crossing(ref)


def test_the_zone_edge_is_located_as_the_reference_solver_locates_it():
    p = Params(ground=Ground(zones=(ZONE,)))
    run = Stepper(p).advance(2500)
    ref = solve_reference(p, 2.5)
    assert ref.success
    assert run["feet_x"][-1] > ZONE.x_min   # the feet entered the zone
    assert abs(run["x"][-1] - ref.s[-1, 0]) < 1e-6


@pytest.mark.parametrize("flat, words", [
    ({"ground.incline": math.nan}, "finite"),
    ({"ground.incline": 1.2}, "outside the allowed range"),
    ({"ground.zones": [0.0, 1.0, 0.5, 0.4, 0.5, 2.0, 0.5, 0.4]}, "overlaps ground.zones[0]"),
    ({"ground.zones": [1.0, 0.5, 0.5, 0.4]}, "x_min = 1.0 m must be below x_max"),
    ({"ground.zones": [0.0, 1.0, -0.5, 0.4]}, "must be > 0"),
    ({"ground.zones": [0.0, 1.0, 0.3, 0.4]}, "exceeds mu_s"),
    ({"ground.zones": [0.0, math.nan, 0.5, 0.4]}, "finite"),
    ({"ground.zones": [0.0, 1.0, 0.5]}, "quadruples"),
])
def test_bad_ground_values_are_refused_in_one_line(flat, words):
    with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("]", r"\]")) as info:
        params_from_flat(flat)
    assert "\n" not in str(info.value)


def test_touching_zones_are_accepted_and_round_trip_through_the_flat_names():
    flat = [0.0, 1.0, 0.5, 0.4, 1.0, 2.0, 0.3, 0.2]
    p = params_from_flat({"ground.zones": flat, "ground.incline": -0.1})
    assert p.ground.flat_zones() == flat and p.ground.incline == -0.1


def test_the_ledger_audits_the_change_from_an_initial_velocity():
    """A reset with a velocity starts with kinetic energy: the residual is 0 at t = 0 and
    stays within the stepper's tolerance, as from rest."""
    st = Stepper(Params())
    start = st.reset(vy=1.5, vx=0.5)
    assert start.energy.initial == pytest.approx(0.5 * 30.0 * (1.5 ** 2 + 0.5 ** 2))
    assert abs(start.energy.residual) < 1e-12
    st.advance(1000)
    assert st.state.energy.relative_residual() < 1e-5


def test_dissipation_totals_never_decrease():
    """Hopping onto the floor and the stops (the released states' RK4 stages used to book
    negative dissipation): stop_loss and ground_loss never drop within a period."""
    p = Params().with_excitation(y_amplitude=700.0, x_omega=20.0, y_omega=20.0)
    chunk = Stepper(p).advance(4000)
    assert chunk.outcome.ok
    for column in ("ground_loss", "stop_loss", "damper_loss", "friction_loss"):
        assert np.diff(chunk[column]).min() >= 0.0, column
    assert chunk["ground_loss"][-1] > 0.0


def test_the_analysis_holding_margin_takes_the_incline():
    """vibro-analyze's static holding margin on a slope: mu_s*m1*g*cos(a) - m1*g*sin(a)."""
    from vibro_ros.model.analysis import analyze
    p = Params(ground=Ground(incline=0.2)).with_excitation(x_offset=0.0)
    margin = analyze(p).static_margin
    assert margin == pytest.approx(p.m1 * p.g * (p.mu_s * math.cos(0.2) - math.sin(0.2)), rel=1e-12)
