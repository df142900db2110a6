"""Swept axes: ``NAME=START:STOP:NUM[:log]`` or ``NAME=V1,V2,...`` -> :class:`Axis`, and the
checks of a grid (no parameter twice, the lane cap) made before anything is allocated."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from vibro_ros.exceptions import ConfigError
from vibro_ros.sweep.expr import MAX_CHARS, parse_number
from vibro_ros.sweep.names import UNITS, check_value, targets

MAX_LANES = 1_000_000


@dataclass(frozen=True)
class Axis:
    """One swept parameter: its name (as given) and its values."""

    name: str
    values: tuple[float, ...]

    @property
    def label(self) -> str:
        unit = UNITS.get(self.name)
        return f"{self.name} [{unit}]" if unit else self.name


def parse_axis(spec: str) -> Axis:
    """``NAME=START:STOP:NUM[:log]`` or ``NAME=V1,V2,...`` -> Axis (ConfigError naming it)."""
    name, sep, rhs = spec.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ConfigError(f"sweep parameter {spec!r} must look like NAME=START:STOP:NUM or "
                          "NAME=V1,V2,...")
    targets(name)
    rhs = rhs.strip()
    what = f"sweep parameter {name!r}"
    if not rhs:
        raise ConfigError(f"{what}: empty range")
    if ":" in rhs:
        parts = rhs.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3].strip() != "log"):
            raise ConfigError(f"{what}: range {rhs!r} must be START:STOP:NUM or START:STOP:NUM:log")
        start, stop = parse_number(parts[0], what), parse_number(parts[1], what)
        try:
            if len(parts[2].strip()) > MAX_CHARS:
                raise ValueError
            num = int(parts[2])
        except ValueError:
            raise ConfigError(f"{what}: NUM {parts[2][:MAX_CHARS]!r} must be a whole number") from None
        if num < 1:
            raise ConfigError(f"{what}: empty range ({num} values)")
        if num > MAX_LANES:      # before the values are allocated
            raise ConfigError(f"{what}: {num} values, more than the {MAX_LANES} lanes a sweep "
                              "may have: coarsen it")
        if len(parts) == 4:
            if start <= 0 or stop <= 0:
                raise ConfigError(f"{what}: a log range needs positive ends, got {start:g}:{stop:g}")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
    else:
        items = [v for v in rhs.split(",") if v.strip()]
        if not items:
            raise ConfigError(f"{what}: empty range")
        if len(items) > MAX_LANES:
            raise ConfigError(f"{what}: {len(items)} values, more than the {MAX_LANES} lanes a "
                              "sweep may have: coarsen it")
        values = np.array([parse_number(v, what) for v in items])
    for v in values:
        check_value(name, float(v))
    return Axis(name, tuple(float(v) for v in values))


def check_axes(axes: Sequence[Axis]) -> None:
    """No parameter twice, no two names setting the same model parameter."""
    if not axes:
        raise ConfigError("nothing to sweep: give at least one -p NAME=SPEC")
    owner: dict[str, str] = {}
    for ax in axes:
        for t in targets(ax.name):
            pair = {ax.name, owner.get(t, ax.name)}
            if t in owner and pair != {"force", "force_angle"}:
                raise ConfigError(f"sweep parameters {owner[t]!r} and {ax.name!r} both set {t!r}")
            owner.setdefault(t, ax.name)
    lanes = math.prod(len(ax.values) for ax in axes)
    if lanes > MAX_LANES:
        raise ConfigError(f"the grid has {lanes} lanes, more than {MAX_LANES}: coarsen it")
