"""Fixtures of the model tests: runs shared by several tests (the shipped scenarios'
parameter sets come from test/conftest.py)."""

from __future__ import annotations

import numpy as np
import pytest

from vibro_ros.model.reference import solve_reference
from vibro_ros.model.simulate import simulate


@pytest.fixture(scope="session")
def default_run(massless_params):
    """4 s at 1 ms (the paper's Fig. 2 window) of the massless scenario, the set compared
    with the paper (config/massless.yaml: the default scenario before the device got feet
    of mass; the measured tolerances of the tests that use it are for this set)."""
    return simulate(massless_params, 4.0)


@pytest.fixture(scope="session")
def default_reference(massless_params):
    """The reference solution of the massless scenario at every millisecond of 4 s."""
    return solve_reference(massless_params, 4.0, t_eval=np.linspace(0.0, 4.0, 4001))
