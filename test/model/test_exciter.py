"""The unbalanced exciter: its force is m*e*w^2 along the rotor angle, its speed follows the
first-order motor law, the kernel's in-period force agrees with the reference solver, and
bad device data is refused in one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.exciter import Excitation, Unbalanced
from vibro_ros.model.params import Params, params_from_flat
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.stepper import Stepper


def unbalanced(base: Params | None = None, **device) -> Params:
    base = base or Params()
    ex = base.excitation
    return base.replace(excitation=Excitation(ex.x, ex.y, "unbalanced", Unbalanced(**device)))


@pytest.mark.parametrize("rotors", [1, 2])
def test_steady_force_amplitude_is_m_e_omega_squared(rotors):
    """After 40 time constants the speed error is e^-40 of the step: the force of one rotor
    has the constant magnitude m*e*w^2, that of the counter-rotating pair is
    2*m*e*w^2*cos(alpha) along the configured line, both to 1e-9 relative."""
    w, tau = 30.0, 0.05
    p = unbalanced(rotors=rotors, speed=w, time_constant=tau, max_acceleration=1e4)
    st = Stepper(p)
    st.advance(int(40 * tau / st.period))
    chunk = st.advance(400)
    assert chunk.outcome.ok
    u = p.excitation.unbalanced
    speed = chunk["rotor1_speed"]
    np.testing.assert_allclose(speed, w, rtol=1e-12)
    fx, fy = chunk["excitation_x"], chunk["excitation_y"]
    if rotors == 1:
        np.testing.assert_allclose(np.hypot(fx, fy), u.amplitude(w), rtol=1e-9)
        theta = u.direction + chunk["rotor1_angle"]
        np.testing.assert_allclose(np.arctan2(fy, fx), np.angle(np.exp(1j * theta)), atol=1e-9)
    else:
        along = fx * math.cos(u.direction) + fy * math.sin(u.direction)
        across = -fx * math.sin(u.direction) + fy * math.cos(u.direction)
        cos_a = np.cos(chunk["rotor1_angle"])
        np.testing.assert_allclose(chunk["rotor2_angle"], chunk["rotor1_angle"], rtol=1e-12)
        np.testing.assert_allclose(along, u.amplitude(w) * cos_a, rtol=0,
                                   atol=1e-9 * u.amplitude(w))
        assert np.abs(across).max() < 1e-9 * u.amplitude(w)
        assert np.abs(along).max() > 0.999 * u.amplitude(w)   # the samples reach the peak


def test_speed_step_response_has_the_configured_time_constant():
    """From rest to the command: w(t) = w_c*(1 - exp(-t/tau)) while the acceleration limit is
    not reached; the time constant read back from every period's speed is tau to 1e-9."""
    w, tau = 20.0, 0.12
    st = Stepper(unbalanced(rotors=1, speed=w, time_constant=tau, max_acceleration=1e4))
    chunk = st.advance(600)
    t, speed = chunk["t"], chunk["rotor1_speed"]
    measured = -t / np.log1p(-speed / w)
    np.testing.assert_allclose(measured, tau, rtol=1e-9)
    at_tau = speed[int(round(tau / st.period)) - 1]
    assert at_tau == pytest.approx(w * (1 - math.exp(-1)), rel=1e-12)


def test_acceleration_limit_ramps_the_speed_then_the_exponential_takes_over():
    """A step of 60 rad/s with tau = 0.1 s asks 600 rad/s^2: the speed ramps at the limit
    (200 rad/s^2) until the error is amax*tau = 20 rad/s, then approaches exponentially."""
    st = Stepper(unbalanced(rotors=1, speed=60.0, time_constant=0.1, max_acceleration=200.0))
    chunk = st.advance(1000)
    t, speed = chunk["t"], chunk["rotor1_speed"]
    ramp = t <= 0.2
    np.testing.assert_allclose(speed[ramp], 200.0 * t[ramp], rtol=1e-12)
    after = t > 0.2
    np.testing.assert_allclose(speed[after], 60.0 - 20.0 * np.exp(-(t[after] - 0.2) / 0.1),
                               rtol=1e-12)


def test_rotor_commands_follow_the_limits():
    p = unbalanced(speed=10.0)
    st = Stepper(p)
    st.set_rotor_speed([25.0, -5.0])
    st.advance(3000)
    assert st.state.rotor_speed == pytest.approx((25.0, -5.0), rel=1e-6)
    st.set_rotor_speed(12.0)
    st.advance(3000)
    assert st.state.rotor_speed == pytest.approx((12.0, 12.0), rel=1e-6)
    for bad, what in ((math.nan, "finite"), (61.0, "max_speed"), ([1.0, 2.0, 3.0], "3 rotor")):
        with pytest.raises(ValueError, match=what):
            st.set_rotor_speed(bad)
    with pytest.raises(ValueError, match="unbalanced"):
        Stepper(Params()).set_rotor_speed(10.0)


def test_the_kernel_force_follows_the_rotor_inside_each_period():
    """The stepper (fixed 1 ms periods) and the reference solver (adaptive steps, its own
    clock) integrate the same closed-form rotor force: they agree over a spin-up and 1.5 s
    of walking as closely as they do with the ideal generator; a force held over each
    period instead would be off by millimetres."""
    p = unbalanced(speed=30.0)
    run = Stepper(p).advance(1500)
    ref = solve_reference(p, 1.5)
    assert ref.success and run.outcome.ok
    assert abs(run["x"][-1] - ref.s[-1, 0]) < 1e-6
    assert abs(run["x"][-1]) > 0.05   # it walked
    assert ref.ledger.relative_residual() < 1e-9


def test_the_ideal_generator_is_the_default_and_carries_no_rotors():
    st = Stepper(Params())
    assert Params().excitation.model == "force"
    assert st.state.rotor_angle == () and st.state.rotor_speed == ()
    st.advance(10)
    assert st.state.rotor_speed == ()


@pytest.mark.parametrize("entry, value, words", [
    ("excitation.model", "crank", "must be one of force, unbalanced"),
    ("excitation.unbalanced.rotors", 3, "must be 1 or 2"),
    ("excitation.unbalanced.unbalance", -0.1, "'excitation.unbalanced.unbalance'"),
    ("excitation.unbalanced.time_constant", 0.0, "time_constant"),
    ("excitation.unbalanced.max_speed", math.nan, "must be finite"),
    ("excitation.unbalanced.speed", 70.0, "exceeds max_speed"),
    # inside [0, 100) kg*m, yet 2*50*|(60^2, 400)| = 3.6e5 N > 1000 body weights (2.9e5 N)
    ("excitation.unbalanced.unbalance", 50.0, "more than the model can integrate"),
    ("excitation.unbalanced.unbalance", 1e3, "outside the allowed range"),
    ("excitation.unbalanced.max_speed", 1e6, "outside the allowed range"),
])
def test_bad_exciter_values_are_refused_in_one_line(entry, value, words):
    with pytest.raises(ConfigError, match=words) as info:
        unbalanced_model = {} if entry == "excitation.model" else {"excitation.model": "unbalanced"}
        params_from_flat({**unbalanced_model, entry: value})
    assert "\n" not in str(info.value)


def test_batch_speed_window_is_whole_rotor_periods():
    """vibro-sweep's mean speed with the rotors: the feet's travel over the largest whole
    number of rotor periods (2*pi/speed) after the transient, as the single stepper gives."""
    from vibro_ros.model.batch import BatchStepper
    speed = 37.0
    p = unbalanced(speed=speed)
    result = BatchStepper([p]).run(3.0, 1.5)
    steps = round(math.floor(1.5 / (2 * math.pi / speed)) * (2 * math.pi / speed) / 1e-3)
    feet = Stepper(p).advance(1500 + steps)["feet_x"]
    assert result.mean_speed[0] == pytest.approx((feet[-1] - feet[1499]) / (steps * 1e-3),
                                                  rel=1e-12)
