"""The IMU's noise: the same seed gives the same samples bit for bit however they are taken,
each sensor has its own stream, and the simulated IMU left at rest reproduces its configured
noise density and bias instability on an Allan deviation (within 10 %)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from vibro_ros.model.params import Excitation
from vibro_ros.model.stepper import Stepper
from vibro_ros.sensors.allan import allan_deviation, fit_noise
from vibro_ros.sensors.devices import Imu
from vibro_ros.sensors.noise import BLOCK, FLOOR, NoiseSource, allan_variance_model, stream
from vibro_ros.sensors.params import DEFAULT_SENSORS, InertialNoise

RATE = 200.0     # [Hz]
# A fast-running IMU for the Allan check: the floor starts within seconds, so 2000 s of
# samples resolve it (the shipped BMI088 numbers need hours: bench/imu_allan.py, docs).
FAST = InertialNoise(noise_density=1e-3, bias_instability=1e-3, bias_random_walk=1e-6,
                     bias_correlation=(0.1, 100.0), bias=(0.3, -0.2, 0.1), range=1e3,
                     resolution=1e-4)


def test_one_by_one_and_in_blocks_give_the_same_bits():
    noise = DEFAULT_SENSORS.imu.accel
    one = NoiseSource(noise, 1 / RATE, stream(5, 0))
    many = NoiseSource(noise, 1 / RATE, stream(5, 0))
    n = BLOCK + 123                       # across a block boundary
    singles = np.array([one.next() for _ in range(n)])
    assert np.array_equal(singles, many.take(n))
    other = NoiseSource(noise, 1 / RATE, stream(6, 0)).take(n)
    assert not np.array_equal(singles, other)


def test_imu_sample_many_equals_sample():
    imu_params = DEFAULT_SENSORS.imu
    stepper = Stepper(_params_at_rest(), period=1e-3)
    states = [stepper.step() for _ in range(50)]
    a, b = Imu(imu_params, 3, (0.0, 9.81)), Imu(imu_params, 3, (0.0, 9.81))
    singles = [a.sample(s) for s in states]
    force, rate = b.sample_many(np.array([s.ax for s in states]), np.array([s.ay for s in states]))
    assert np.array_equal(np.array([f for f, _ in singles]), force)
    assert np.array_equal(np.array([w for _, w in singles]), rate)


def test_the_bank_of_gauss_markov_processes_has_the_configured_floor():
    flicker = dataclasses.replace(FAST, noise_density=0.0, bias_random_walk=0.0)
    tau = np.geomspace(1.0, 30.0, 9)      # inside the band (0.1 .. 100 s), 10x off its ends
    floor = np.sqrt(allan_variance_model(flicker, tau))
    assert floor == pytest.approx(FLOOR * FAST.bias_instability, rel=0.01)   # measured 0.8 %


def _params_at_rest():
    from vibro_ros.model.params import Params
    return Params(excitation=Excitation())


def test_imu_at_rest_reproduces_noise_density_and_bias_instability():
    """2000 s of the IMU on the resting robot (the compiled model stepped at 1 kHz, sampled at
    200 Hz), read as a lab reads a real one: Allan deviation, then the IEEE 952 terms fitted."""
    stepper = Stepper(_params_at_rest(), period=1e-3)
    seconds, every = 2000, round(1e3 / RATE)
    chunk = stepper.advance(int(seconds * 1e3))
    ax, ay = chunk["ax"][every - 1::every], chunk["ay"][every - 1::every]
    imu = Imu(dataclasses.replace(DEFAULT_SENSORS.imu, rate=RATE, accel=FAST, gyro=FAST), 11, (0.0, 9.81))
    force, rate = imu.sample_many(ax, ay)
    assert force.mean(axis=0) == pytest.approx(np.array(FAST.bias) + [0.0, 0.0, 9.81], abs=0.01)
    for signal in (force, rate):
        tau, adev = allan_deviation(signal, 1 / RATE)
        inside = (tau >= 0.02) & (tau <= 100.0 / 3)
        for axis in range(3):
            fit = fit_noise(tau[inside], adev[inside, axis])
            assert fit.noise_density == pytest.approx(FAST.noise_density, rel=0.10)
            assert fit.bias_instability == pytest.approx(FAST.bias_instability, rel=0.10)
