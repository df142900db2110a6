"""The ground the robot walks on: its incline and zones of other friction along the path.

The model's axes are the ground's (paper axes: x along the ground, forward; y normal to it).
An ``incline`` alpha tilts the ground: positive rises forward (walking forward is uphill).
Gravity then has the components ``(-g*sin(alpha), -g*cos(alpha))`` in these axes. The rest
geometry (phi10, phi20, l_db0) is the robot's standing on that ground: the exact preloads
carry both components of the body's weight (the paper's eq. 13 with the incline).

Friction zones: x ranges [x_min, x_max) along the ground [m], from the feet's position at
the reset, each with its own mu_s and mu_k; elsewhere the scenario's mu_s, mu_k. The feet
take the coefficients of the zone their position x_f is in, the body's bottom those of the
zone under the body's x; both change exactly at a zone's edge (a switching function of the
kernel, located as every other mode switch).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

from vibro_ros.exceptions import ConfigError

MAX_ZONES = 8
# |incline| below this [rad] (60 deg): steeper ground is a wall for a walking robot.
MAX_INCLINE = math.pi / 3


@dataclass(frozen=True)
class FrictionZone:
    """A stretch of ground with its own friction.

    Attributes
    ----------
    x_min, x_max : float
        The stretch [x_min, x_max) along the ground [m], x_min < x_max.
    mu_s, mu_k : float
        Its static and kinetic friction coefficients [-], 0 < mu_k <= mu_s.
    """

    x_min: float
    x_max: float
    mu_s: float
    mu_k: float


@dataclass(frozen=True)
class Ground:
    """The ground: incline and friction zones (validated by :class:`Params`).

    Attributes
    ----------
    incline : float
        Slope of the ground [rad], in (-pi/3, pi/3); positive rises forward.
    zones : tuple of FrictionZone
        At most MAX_ZONES stretches, in increasing x, not overlapping (they may touch).
    """

    incline: float = 0.0
    zones: tuple[FrictionZone, ...] = ()

    def flat_zones(self) -> list[float]:
        """The zones as one flat list [x_min, x_max, mu_s, mu_k, ...] (the ROS parameter and
        scenario-file form of ``ground.zones``)."""
        return [float(v) for z in self.zones for v in (z.x_min, z.x_max, z.mu_s, z.mu_k)]


def zones_from_flat(values: Sequence[Any]) -> tuple[FrictionZone, ...]:
    """``ground.zones`` as a flat list of quadruples -> FrictionZone records; ConfigError for a
    length that is no multiple of 4 or an entry that is not a number."""
    if isinstance(values, (str, bytes)) or not isinstance(values, (list, tuple)):
        raise ConfigError(f"parameter 'ground.zones' must be a list [x_min, x_max, mu_s, mu_k, "
                          f"...], got {values!r}")
    if len(values) % 4:
        raise ConfigError(f"parameter 'ground.zones' must hold quadruples [x_min, x_max, mu_s, "
                          f"mu_k, ...], got {len(values)} numbers")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f"parameter 'ground.zones' must hold numbers, got {v!r}")
    return tuple(FrictionZone(*map(float, values[i:i + 4])) for i in range(0, len(values), 4))


def validate_ground(g: Ground) -> None:
    """Check ``g`` (the incline made a float in place); ConfigError naming what is wrong."""
    a = g.incline
    if isinstance(a, bool) or not isinstance(a, (int, float)) or not math.isfinite(a):
        raise ConfigError(f"parameter 'ground.incline' must be a finite number, got {a!r}")
    if abs(a) >= MAX_INCLINE:
        raise ConfigError(f"parameter 'ground.incline' = {a!r} rad is outside the allowed range "
                          f"(-{MAX_INCLINE:.6g}, {MAX_INCLINE:.6g}) (60 deg)")
    object.__setattr__(g, "incline", float(a))
    zones = g.zones
    if not isinstance(zones, tuple) or not all(isinstance(z, FrictionZone) for z in zones):
        raise ConfigError(f"parameter 'ground.zones' must be a tuple of FrictionZone, got "
                          f"{zones!r}")
    if len(zones) > MAX_ZONES:
        raise ConfigError(f"parameter 'ground.zones' holds {len(zones)} zones; at most {MAX_ZONES}")
    for i, z in enumerate(zones):
        where = f"ground.zones[{i}]"
        for name in ("x_min", "x_max", "mu_s", "mu_k"):
            v = getattr(z, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"{where}: {name} must be a finite number, got {v!r}")
        if not z.x_min < z.x_max:
            raise ConfigError(f"{where}: x_min = {z.x_min!r} m must be below x_max = {z.x_max!r} m")
        if not (z.mu_s > 0.0 and z.mu_k > 0.0):
            raise ConfigError(f"{where}: mu_s = {z.mu_s!r} and mu_k = {z.mu_k!r} must be > 0")
        if z.mu_k > z.mu_s:
            raise ConfigError(f"{where}: mu_k = {z.mu_k!r} exceeds mu_s = {z.mu_s!r}")
        if i and z.x_min < zones[i - 1].x_max:
            raise ConfigError(f"{where} [{z.x_min:g}, {z.x_max:g}) overlaps ground.zones[{i - 1}] "
                              f"[{zones[i - 1].x_min:g}, {zones[i - 1].x_max:g}) (zones must be "
                              "in increasing x and not overlap)")


def partition(g: Ground, mu_s: float, mu_k: float) -> tuple[list[float], list[tuple[float, float]]]:
    """The ground cut at every zone edge: (edges e_0 < e_1 < ..., (mu_s, mu_k) of each interval
    (-inf, e_0), [e_0, e_1), ..., [e_last, inf)); ``mu_s``, ``mu_k``: the ground outside zones.
    Edges where two zones touch appear once."""
    edges: list[float] = []
    mus: list[tuple[float, float]] = [(mu_s, mu_k)]
    for z in g.zones:
        if edges and edges[-1] == z.x_min:
            mus[-1] = (z.mu_s, z.mu_k)
        else:
            edges.append(z.x_min)
            mus.append((z.mu_s, z.mu_k))
        edges.append(z.x_max)
        mus.append((mu_s, mu_k))
    return edges, mus


def interval_of(edges: Sequence[float], x: float) -> int:
    """Index of the interval of :func:`partition` that holds ``x`` [m] (edges belong to the
    interval on their right)."""
    return sum(1 for e in edges if e <= x)


__all__ = ["FrictionZone", "Ground", "MAX_INCLINE", "MAX_ZONES", "interval_of", "partition",
           "validate_ground", "zones_from_flat"]
