"""Intervals at the optimum (vibro_ros.fit.stats.analyse)."""

from __future__ import annotations

import numpy as np

from vibro_ros.fit.names import FreeParameter
from vibro_ros.fit.stats import analyse


def test_no_interval_is_narrower_than_the_white_noise_one():
    # Parameter a's scores alternate in sign (a residual anticorrelated from sample to
    # sample): the long-run estimate of its variance falls below the classical one; b's is
    # about the classical one. Each parameter's variance must be at least s^2 (J^T J)^-1.
    rng = np.random.default_rng(3)
    n = 2000
    r = np.where(np.arange(n) % 2, 1.0, -1.0) + 0.1 * rng.standard_normal(n)
    J = np.column_stack([np.ones(n), rng.standard_normal(n)])
    free = [FreeParameter("a", -1e6, 1e6, False), FreeParameter("b", -1e6, 1e6, False)]
    out = analyse(J, r, free, np.zeros(2), [n], [8])
    classical = out["s2"] * np.linalg.inv(J.T @ J)
    assert not out["unidentifiable"]
    assert np.all(np.diag(out["cov"]) >= np.diag(classical) * (1 - 1e-9))
    # and the floor keeps the correlation the sandwich found
    sd = np.sqrt(np.diag(out["cov"]))
    assert abs(out["correlation"][0, 1] - out["cov"][0, 1] / (sd[0] * sd[1])) < 1e-12
