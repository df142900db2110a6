"""Fixtures of the model tests: the shipped scenarios, and runs shared by several tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vibro_ros.config import load_scenario
from vibro_ros.model.reference import solve_reference
from vibro_ros.model.simulate import simulate

CONFIG = Path(__file__).resolve().parents[2] / "config"


@pytest.fixture(scope="session")
def config_dir() -> Path:
    """The shipped scenario files."""
    return CONFIG


@pytest.fixture(scope="session")
def default_params():
    return load_scenario(CONFIG / "default.yaml").params


@pytest.fixture(scope="session")
def paper_params():
    return load_scenario(CONFIG / "paper.yaml").params


@pytest.fixture(scope="session")
def default_run(default_params):
    """4 s of the default scenario at 1 ms (the paper's Fig. 2 window)."""
    return simulate(default_params, 4.0)


@pytest.fixture(scope="session")
def default_reference(default_params):
    """The reference solution of the default scenario at every millisecond of 4 s."""
    return solve_reference(default_params, 4.0, t_eval=np.linspace(0.0, 4.0, 4001))
