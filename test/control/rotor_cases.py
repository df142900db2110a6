"""The robots the rotor loop is tested on (config/unbalanced.yaml's robot off the map), shared
by test_rotor_control, test_twin and their conftest's ``rotor_runs``."""

from __future__ import annotations

import math

from vibro_ros.model.ground import FrictionZone, Ground


def friction(params, factor):
    return params.replace(mu_s=params.mu_s * factor, mu_k=params.mu_k * factor)


CASES = {
    "friction -20 %": lambda p: friction(p, 0.8),
    "friction +20 %": lambda p: friction(p, 1.2),
    # +20 % friction from 1.0 m on: the robot enters it early in the 0.15 m/s step
    "zone": lambda p: p.replace(ground=Ground(0.0, (FrictionZone(1.0, 2.5, p.mu_s * 1.2,
                                                                 p.mu_k * 1.2),))),
    "incline +5 deg": lambda p: p.replace(ground=Ground(math.radians(5.0))),
}
