"""Fixtures of the control tests: one small speed map of the default scenario, the rotor map
of config/unbalanced.yaml, and the rotor program run on each robot of rotor_cases, shared."""

from __future__ import annotations

import math

import pytest

from vibro_ros.config import load_scenario
from vibro_ros.control import ControlRanges, Planner, SpeedLoop, SpeedMap, program, run_schedule
from vibro_ros.control.schedule import ROTOR_HOLD, ROTOR_PROGRAM_SPEEDS
from vibro_ros.sweep import natural_frequencies
from rotor_cases import CASES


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


@pytest.fixture(scope="session")
def rotor_params(config_dir):
    return load_scenario(config_dir / "unbalanced.yaml").params


@pytest.fixture(scope="session")
def rotor_map(rotor_params):
    """The node's default rotor map of config/unbalanced.yaml (121 rotor speeds)."""
    return SpeedMap.compute_rotors(rotor_params)


@pytest.fixture(scope="session")
def rotor_runs(rotor_params, rotor_map):
    """The rotor program (8 s a step) closed on the body by the loop as shipped (the twin
    on), per robot of rotor_cases.CASES: {name: ScheduleRun}."""
    steps = program(ROTOR_PROGRAM_SPEEDS, ROTOR_HOLD)
    return {name: run_schedule(make(rotor_params), SpeedLoop(Planner(rotor_map),
                                                             twin=rotor_params),
                               steps, len(steps) * ROTOR_HOLD, position="x")
            for name, make in CASES.items()}
