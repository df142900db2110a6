"""Fixtures of the control tests: one small speed map of the default scenario, shared."""

from __future__ import annotations

import math

import pytest

from vibro_ros.control import ControlRanges, SpeedMap
from vibro_ros.sweep import natural_frequencies


@pytest.fixture(scope="session")
def drive_ranges(default_params):
    """One family of the default ranges (0.9 omega2, 30 degrees, F1y a quarter period ahead),
    25 force amplitudes up to 600 N: the family the full default map drives with (see
    docs/speed_control.md), small enough to compute in a fraction of a second."""
    omega2 = 2 * math.pi * natural_frequencies(default_params)[1]
    return ControlRanges((0.9 * omega2,), (math.radians(30.0),), (math.pi / 2,), 600.0,
                         (default_params.m1 + default_params.foot_mass) * default_params.g, 25)


@pytest.fixture(scope="session")
def drive_map(default_params, drive_ranges):
    return SpeedMap.compute(default_params, drive_ranges)
