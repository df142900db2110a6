"""The twin's own unbalanced exciter and ground friction (independent of the model's code).

:class:`TwinRotors` integrates the motor law dw/dt = clip((w_c - w)/tau, -a_max, a_max) and
the rotor angle with the classical RK4 method, one MuJoCo step at a time (the model solves
the same law in closed form), and gives the rotors' force on the body at the step's midpoint
from the mass's acceleration about its axle. :func:`zone_friction` is the coefficient of the
ground under a position (the model locates the zone edges as events; the twin takes the
coefficient at each step's start).
"""

from __future__ import annotations

import math

import numpy as np

from vibro_ros.model.params import Params


class TwinRotors:
    """The rotors of one robot (``params.excitation.unbalanced``), at rest at t = 0."""

    def __init__(self, params: Params) -> None:
        u = params.excitation.unbalanced
        self.active = params.excitation.model == "unbalanced"
        self.n = u.rotors
        self.me, self.direction = u.unbalance, u.direction
        self.tau, self.amax = u.time_constant, u.max_acceleration
        self.command = np.full(self.n, u.speed)
        self.sense = np.array([1.0, -1.0][:self.n])
        self.angle = np.zeros(self.n)   # [rad], each in its own sense of rotation
        self.speed = np.zeros(self.n)   # [rad/s]

    def reset(self) -> None:
        """Rotors at rest, angle 0."""
        self.angle[:] = 0.0
        self.speed[:] = 0.0

    def _acc(self, w: np.ndarray) -> np.ndarray:
        return np.clip((self.command - w) / self.tau, -self.amax, self.amax)

    def force(self, angle: np.ndarray, w: np.ndarray) -> tuple[float, float]:
        """(fx, fy) [N] on the body of the rotors at ``angle`` [rad], speed ``w`` [rad/s]."""
        dw = self._acc(w)
        theta = self.direction + self.sense * angle
        w2 = w * w
        fx = self.me * (w2 * np.cos(theta) + self.sense * dw * np.sin(theta))
        fy = self.me * (w2 * np.sin(theta) - self.sense * dw * np.cos(theta))
        return float(fx.sum()), float(fy.sum())

    def step(self, dt: float) -> tuple[float, float]:
        """Advance ``dt`` [s] (RK4 on angle and speed); returns the force at the midpoint [N]."""
        a, w = self.angle, self.speed
        k1a, k1w = w, self._acc(w)
        a2, w2 = a + 0.5 * dt * k1a, w + 0.5 * dt * k1w
        k2a, k2w = w2, self._acc(w2)
        a3, w3 = a + 0.5 * dt * k2a, w + 0.5 * dt * k2w
        k3a, k3w = w3, self._acc(w3)
        a4, w4 = a + dt * k3a, w + dt * k3w
        k4a, k4w = w4, self._acc(w4)
        mid_a = a + 0.5 * dt * w + dt * dt / 8.0 * k1w   # Taylor to the midpoint's order
        mid_w = w + 0.25 * dt * (k1w + k2w)
        force = self.force(mid_a, mid_w)
        self.angle = (a + dt / 6.0 * (k1a + 2.0 * (k2a + k3a) + k4a)) % (2.0 * math.pi)
        self.speed = w + dt / 6.0 * (k1w + 2.0 * (k2w + k3w) + k4w)
        return force


def zone_friction(params: Params, x: float, kinetic: bool = True) -> float:
    """The friction coefficient [-] of the ground under ``x`` [m] (from the feet's start):
    a zone's mu_k (or mu_s), else the scenario's."""
    for z in params.ground.zones:
        if z.x_min <= x < z.x_max:
            return z.mu_k if kinetic else z.mu_s
    return params.mu_k if kinetic else params.mu_s


__all__ = ["TwinRotors", "zone_friction"]
