"""Sensor parameters: the shipped defaults load, every value is checked against its range,
and a bad one is refused with one line naming the parameter and the value."""

from __future__ import annotations

import math

import pytest

from vibro_ros.config import load_scenario, scenario_from_flat
from vibro_ros.exceptions import ConfigError
from vibro_ros.sensors.params import (DEFAULT_SENSORS, G0, SPECS, sensors_from_flat,
                                      sensors_to_flat)


def test_default_yaml_turns_the_imu_and_the_encoder_on_with_bmi088_noise(config_dir):
    sensors = load_scenario(config_dir / "default.yaml").sensors
    assert sensors.imu.enabled and sensors.encoder.enabled and not sensors.tracked_pose.enabled
    # BMI088: 160 ug/sqrt(Hz), 0.014 deg/s/sqrt(Hz); AS5600: 12 bits
    assert sensors.imu.accel.noise_density == pytest.approx(160e-6 * G0, rel=1e-6)
    assert sensors.imu.gyro.noise_density == pytest.approx(math.radians(0.014), rel=1e-6)
    assert sensors.encoder.counts_per_revolution == 4096


def test_flat_names_round_trip():
    flat = sensors_to_flat(DEFAULT_SENSORS)
    assert set(flat) == set(SPECS)
    assert sensors_from_flat(flat) == DEFAULT_SENSORS
    changed = sensors_from_flat({"sensors.seed": 7, "sensors.imu.gyro.bias.z": 0.25})
    assert changed.seed == 7 and changed.imu.gyro.bias == (0.002, -0.003, 0.25)


@pytest.mark.parametrize("name, value, words", [
    ("sensors.imu.accel.noise_density", -1e-3, "outside the allowed range [0, 1000]"),
    ("sensors.imu.gyro.bias_random_walk", math.nan, "finite number"),
    ("sensors.imu.rate", 0.0, "outside the allowed range (0, 100000]"),
    ("sensors.encoder.counts_per_revolution", 1, "outside the allowed range [2, "),
    ("sensors.encoder.counts_per_revolution", 4096.5, "integer"),
    ("sensors.seed", -3, "outside the allowed range [0, "),
    ("sensors.imu.enabled", "yes", "true or false"),
    ("sensors.faults.dropout.sensor", "lidar", "one of"),
    ("sensors.tracked_pose.latency", -0.01, "outside the allowed range [0, 86400]"),
    ("sensors.faults.stuck_rotor.duration", 1e300, "outside the allowed range [0, 86400]"),
])
def test_bad_values_are_refused_with_one_line_naming_them(name, value, words):
    with pytest.raises(ConfigError) as info:
        scenario_from_flat({name: value}, source="test.yaml")
    text = str(info.value)
    assert "\n" not in text and name in text and repr(value) in text and words in text


def test_bias_correlation_band_must_be_ordered():
    with pytest.raises(ConfigError, match="bias_correlation_min <= bias_correlation_max"):
        sensors_from_flat({"sensors.imu.accel.bias_correlation_min": 10.0,
                           "sensors.imu.accel.bias_correlation_max": 1.0})


def test_unknown_sensor_names_are_refused():
    with pytest.raises(ConfigError, match="sensors.imu.nosie_density"):
        scenario_from_flat({"sensors.imu.nosie_density": 1.0})

