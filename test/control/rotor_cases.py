"""The robots the rotor loop is tested on (config/unbalanced.yaml's robot off the map), shared
by test_rotor_control, test_twin and their conftest's ``rotor_runs``."""

from __future__ import annotations

import math

from vibro_ros.model.ground import FrictionZone, Ground


def friction(params, factor):
    return params.replace(mu_s=params.mu_s * factor, mu_k=params.mu_k * factor)


def zones(params, *spans):
    """``params`` on level ground with friction zones ``(x_min, x_max, factor)`` [m, -]."""
    return params.replace(ground=Ground(0.0, tuple(
        FrictionZone(lo, hi, params.mu_s * f, params.mu_k * f) for lo, hi, f in spans)))


# the friction zones and where the robot is at the step down to 0.05 m/s (24 s)
ZONES = {"zone entered": (1.0, 2.5, 1.2), "zone crossed": (1.1, 1.7, 1.2)}

CASES = {
    "friction -20 %": lambda p: friction(p, 0.8),
    "friction +20 %": lambda p: friction(p, 1.2),
    # +20 % friction from 1.0 m on: entered early in the 0.15 m/s step, still in it at 24 s
    "zone entered": lambda p: zones(p, ZONES["zone entered"]),
    # the bench's zone (bench/speed_rotors.py): entered and left in the 0.15 m/s step, left
    # 1 s before the step down
    "zone crossed": lambda p: zones(p, ZONES["zone crossed"]),
    "incline +5 deg": lambda p: p.replace(ground=Ground(math.radians(5.0))),
}
