"""The sensors on the sim's step count: what each reads from the walking model, when each
sample is delivered (latency, spikes, dropouts), the stuck rotor's window, and that a run
gives the same samples whatever the stepping."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vibro_ros.model.params import AxisExcitation
from vibro_ros.model.stepper import Stepper
from vibro_ros.sensors.params import DEFAULT_SENSORS, sensors_from_flat
from vibro_ros.sensors.suite import SensorSuite

RATE = 1000.0   # [Hz] physics


def run(params, sensors, seconds: float, hop: int = 1):
    """Step ``params`` for ``seconds``, calling the suite when it is due; deliveries with the
    step they came at, and the true states by step."""
    stepper = Stepper(params, period=1.0 / RATE)
    suite = SensorSuite(sensors, params, RATE)
    out, states, steps = [], {0: stepper.state}, 0
    while steps < seconds * RATE:
        end = min(suite.next_step, steps + hop)
        while steps < end:
            state = stepper.step()
            steps += 1
            states[steps] = state
        if steps == suite.next_step:
            out += [(steps, d) for d in suite.at(steps, states[steps])]
    return out, states, suite


def test_in_motion_the_imu_reads_the_models_acceleration_minus_gravity(default_params):
    """Walking (stick, slip, the feet in the air): measured - (a - g) is the noise, with the
    per-sample spread the noise model gives and the configured bias as its mean."""
    deliveries, states, suite = run(default_params, DEFAULT_SENSORS, 20.0)
    imu = [(step, d) for step, d in deliveries if d.sensor == "imu"]
    assert len(imu) == 20 * 200
    true = np.array([[states[d.stamp].ax, 0.0, states[d.stamp].ay + default_params.g]
                     for _, d in imu])
    assert np.ptp(true[:, 0]) > 10.0 and np.ptp(true[:, 2]) > 10.0   # it does move
    error = np.array([d.data[0] for _, d in imu]) - true
    accel = DEFAULT_SENSORS.imu.accel
    sigma = math.sqrt(suite.devices["imu"].covariances()[0])
    # the mean: the constant bias, give or take the bias instability and the mean's spread
    assert error.mean(axis=0) == pytest.approx(accel.bias, abs=3 * accel.bias_instability
                                               + 4 * sigma / math.sqrt(len(error)))
    assert error.std(axis=0) == pytest.approx(sigma, rel=0.05)


def test_the_models_acceleration_is_the_derivative_of_its_velocity(default_params):
    """State.ax, ay are the kernel's accelerations at each period's end: their trapezoid over a
    period matches the change of velocity where the motion is smooth (no switch inside)."""
    stepper = Stepper(default_params, period=1e-4)
    states = [stepper.step() for _ in range(20000)]
    smooth = [(a, b) for a, b in zip(states, states[1:]) if b.events == 0]
    assert len(smooth) > 15000
    for a, b in smooth:
        for v0, v1, a0, a1 in ((a.vx, b.vx, a.ax, b.ax), (a.vy, b.vy, a.ay, b.ay)):
            # trapezoid error ~ dt^3 * jerk' / 12; the legs' fastest mode is ~70 Hz
            assert (v1 - v0) / 1e-4 == pytest.approx(0.5 * (a0 + a1), abs=2e-3 + 1e-3 * abs(a1))


def test_the_encoder_counts_the_generator_rotor(default_params):
    deliveries, states, _ = run(default_params, DEFAULT_SENSORS, 2.0)
    enc = [d for _, d in deliveries if d.sensor == "encoder"]
    assert len(enc) == 400
    count = 2 * math.pi / 4096
    omega = default_params.excitation.x.omega
    for d in enc[10:]:
        (angle,), (speed,) = d.data[1], d.data[2]
        assert (angle / count) == pytest.approx(round(angle / count), abs=1e-6)   # whole counts
        true = omega * states[d.stamp].t + default_params.excitation.x.phase
        assert angle == pytest.approx(true, abs=count + 5 * 1.5e-3)
        # speed over the 20 ms window: within two counts' worth of the true speed (+ noise)
        assert speed == pytest.approx(omega, abs=(2 * count + 8 * 1.5e-3) / 0.02)


def test_latency_dropout_and_spike_shape_the_delivery(default_params):
    sensors = sensors_from_flat({
        "sensors.tracked_pose.enabled": True, "sensors.tracked_pose.latency": 0.012,
        "sensors.faults.dropout.sensor": "imu", "sensors.faults.dropout.start": 0.5,
        "sensors.faults.dropout.duration": 0.25,
        "sensors.faults.latency_spike.sensor": "tracked_pose",
        "sensors.faults.latency_spike.start": 1.0, "sensors.faults.latency_spike.duration": 0.2,
        "sensors.faults.latency_spike.latency": 0.3})
    deliveries, _, suite = run(default_params, sensors, 2.0)
    imu = [d.stamp for _, d in deliveries if d.sensor == "imu"]
    assert not [s for s in imu if 500 <= s < 750]            # lost in the dropout
    assert suite.counts["imu"].dropped == 50 and len(imu) == 400 - 50
    pose = [(step, d.stamp) for step, d in deliveries if d.sensor == "tracked_pose"]
    delays = {stamp: step - stamp for step, stamp in pose}
    assert all(delays[s] == 12 for s in delays if s < 1000 or s >= 1500)
    assert all(delays[s] == 312 for s in delays if 1000 <= s < 1200)
    # in order: the samples after the spike wait behind the delayed ones (a link delivers in order)
    assert [stamp for _, stamp in pose] == sorted(stamp for _, stamp in pose)
    assert all(step >= 1200 + 312 - 10 for step, stamp in pose if 1200 <= stamp < 1500)
    assert suite.counts["tracked_pose"].delayed == 20


def test_a_stuck_rotor_freezes_the_encoder(default_params):
    sensors = sensors_from_flat({"sensors.faults.stuck_rotor.start": 0.5,
                                 "sensors.faults.stuck_rotor.duration": 0.3})
    deliveries, _, suite = run(default_params, sensors, 1.0)
    assert suite.jammed(500) and suite.jammed(799) and not suite.jammed(800)
    stuck = [d for _, d in deliveries if d.sensor == "encoder" and 520 <= d.stamp < 800]
    count = 2 * math.pi / 4096
    omega = default_params.excitation.x.omega
    angles = np.array([d.data[1][0] for d in stuck])
    # one angle, the one at the jam (0.5 s), give or take the encoder's noise of ~1 count
    assert angles == pytest.approx(omega * 0.5, abs=count + 5 * 1.5e-3)
    speeds = np.array([d.data[2][0] for d in stuck])
    assert np.abs(speeds).max() <= (count + 10 * 1.5e-3) / 0.02      # at rest: noise only
    after = [d for _, d in deliveries if d.sensor == "encoder" and d.stamp >= 830]
    assert after and all(d.data[2][0] == pytest.approx(omega, abs=1.5) for d in after)
    assert "stuck_rotor" in suite.active(600) and not suite.active(900)


def test_the_same_seed_gives_the_same_samples_whatever_the_stepping(default_params):
    sensors = dataclasses.replace(sensors_from_flat({"sensors.tracked_pose.enabled": True}),
                                  seed=42)
    a, _, _ = run(default_params, sensors, 1.0, hop=1)
    b, _, _ = run(default_params, sensors, 1.0, hop=97)
    assert len(a) == len(b) > 0
    for (sa, da), (sb, db) in zip(a, b):
        assert sa == sb and da.sensor == db.sensor and da.stamp == db.stamp
        assert repr(da.data) == repr(db.data)                  # the same bits
    c, _, _ = run(default_params, dataclasses.replace(sensors, seed=43), 1.0)
    assert repr([d.data for _, d in c]) != repr([d.data for _, d in a])


def test_on_an_incline_the_imu_at_rest_reads_gravity_in_the_grounds_axes(default_params):
    """The body frame is the ground's: on a 5 deg incline rising forward, at rest the
    accelerometer reads (g sin a, 0, g cos a) (BMI088 convention: +1 g on z when level)."""
    alpha = math.radians(5.0)
    params = default_params.replace(ground=dataclasses.replace(default_params.ground, incline=alpha),
                                    excitation=dataclasses.replace(default_params.excitation,
                                                                   x=AxisExcitation(),
                                                                   y=AxisExcitation()))
    quiet = sensors_from_flat({f"sensors.imu.accel.{n}": 0.0 for n in (
        "noise_density", "bias_instability", "bias_random_walk", "bias.x", "bias.y", "bias.z",
        "resolution")})
    deliveries, states, _ = run(params, quiet, 0.5)
    force = np.array([d.data[0] for _, d in deliveries if d.sensor == "imu"])
    g = params.g
    assert force[-1] == pytest.approx([g * math.sin(alpha), 0.0, g * math.cos(alpha)], abs=1e-9)


def test_with_the_unbalanced_exciter_the_encoders_count_the_rotors(config_dir):
    from vibro_ros.config import load_scenario
    params = load_scenario(config_dir / "unbalanced.yaml").params
    deliveries, states, suite = run(params, DEFAULT_SENSORS, 3.0)
    enc = [d for _, d in deliveries if d.sensor == "encoder"]
    assert suite.encoder_joints == ("exciter_rotor1", "exciter_rotor2") and len(enc) == 600
    count = 2 * math.pi / 4096
    last = enc[-1]
    state = states[last.stamp]
    for i in range(2):
        # multi-turn: the counted angle is the model's angle plus whole turns
        turns = (last.data[1][i] - state.rotor_angle[i]) / (2 * math.pi)
        assert turns == pytest.approx(round(turns), abs=(count + 5 * 1.5e-3) / (2 * math.pi))
        assert round(turns) > 5                      # it has spun up and kept counting
        assert last.data[2][i] == pytest.approx(state.rotor_speed[i], abs=0.5)
