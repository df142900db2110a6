"""The fit's Jacobian beside a cliff of the cost (vibro_ros.fit.solve.Problem.jac).

A stick-slip event that appears or vanishes under a tiny parameter change shifts all later
motion: the residual jumps. A forward difference across that jump gives a column that is
mostly the jump; the two-sided (robust) Jacobian takes the side without it."""

from __future__ import annotations

import numpy as np
import pytest

from vibro_ros.fit.names import FreeParameter
from vibro_ros.fit.solve import FD_STEP, Problem


class _Cliff(Problem):
    """r(theta) = slope * theta, plus ``jump`` once theta > edge: no model runs."""

    def __init__(self, edge: float, jump: float = 1e3) -> None:
        self.free = [FreeParameter("c2", 0.0, 1e3, False)]
        self.edge, self.jump, self.slope = edge, jump, np.array([1.0, -2.0, 0.5])

    def evaluate(self, thetas):
        return [self.slope * t[0] + (self.jump if t[0] > self.edge else 0.0) for t in thetas]


BOUNDS = (np.array([-10.0]), np.array([10.0]))


def test_a_forward_difference_across_a_cliff_is_the_jump_not_the_slope():
    problem = _Cliff(edge=0.5 * FD_STEP)
    forward = problem.jac(np.zeros(1), BOUNDS)
    assert np.linalg.norm(forward[:, 0]) > 1e6      # the jump over the step, not the slope


def test_the_robust_jacobian_takes_the_side_without_the_cliff():
    for edge in (0.5 * FD_STEP, -0.5 * FD_STEP):
        J = _Cliff(edge=edge).jac(np.zeros(1), BOUNDS, robust=True)
        assert J[:, 0] == pytest.approx([1.0, -2.0, 0.5], rel=1e-9)


def test_away_from_a_cliff_the_robust_jacobian_is_the_optimizers_own():
    class Curved(_Cliff):
        def evaluate(self, thetas):
            return [np.array([t[0] ** 2, np.sin(t[0])]) for t in thetas]

    problem, theta = Curved(edge=np.inf), np.array([0.3])
    J = problem.jac(theta, BOUNDS, robust=True)
    assert np.array_equal(J, problem.jac(theta, BOUNDS))
    assert J[:, 0] == pytest.approx([0.6, np.cos(0.3)], rel=1e-3)
