"""Which parameters a fit may free, their bounds and the coordinates the optimizer moves in.

The names are the scenario-file keys (:data:`vibro_ros.model.params.SCALAR_RANGES`) and the
code names of excitation entries (:data:`vibro_ros.model.params.EXCITATION_NAMES`). Read-only
for a fit: ``g`` (a constant of nature, not a property of the robot), every excitation
``omega`` (the commanded frequency: known, not estimated), ``allow_unstable`` and the node's
settings. Bounds are each parameter's own range (``SCALAR_RANGES``).

Coordinates: a parameter whose range is (0, inf) or [0, inf) and whose starting value is
positive is fitted as its logarithm (a relative step, the same for a stiffness of 1e4 N/m and
a friction coefficient of 0.5, and the bound 0 can never be crossed); the others (angles,
ratios, phases, offsets, a value starting at 0) linearly within their range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import EXCITATION_NAMES, SCALAR_RANGES, Params, params_from_flat, params_to_flat

READ_ONLY = {"g": "gravity is a constant of nature, not a property of the robot",
             "allow_unstable": "it is a switch, not a physical parameter",
             **{n: "the excitation frequency is the command, known rather than estimated"
                for n in EXCITATION_NAMES if n.endswith("omega")}}
FITTABLE = tuple([n for n in SCALAR_RANGES if n not in READ_ONLY]
                 + [n for n in EXCITATION_NAMES if n not in READ_ONLY])
# Excitation entries have no range of their own: amplitudes and offsets are bounded by the
# model's force limit when the candidate is built; phases are periodic.
_EXCITATION_RANGE = {"amplitude": (-math.inf, math.inf), "offset": (-math.inf, math.inf),
                     "phase": (-2 * math.pi, 4 * math.pi)}


@dataclass(frozen=True)
class FreeParameter:
    """One fitted parameter.

    Attributes
    ----------
    name : str
        Scenario key or excitation code name.
    low, high : float
        Its range (SI units of the parameter).
    log : bool
        Fitted as ln(value) (positive ranges) instead of the value.
    """

    name: str
    low: float
    high: float
    log: bool

    def to_theta(self, value: float) -> float:
        """The optimizer's coordinate of a value."""
        return math.log(value) if self.log else value

    def to_value(self, theta: float) -> float:
        """The value of an optimizer coordinate."""
        return math.exp(theta) if self.log else theta

    def theta_bounds(self) -> tuple[float, float]:
        """Bounds in the optimizer's coordinate (open ends nudged inside)."""
        if self.log:
            return (-math.inf, math.log(self.high) if math.isfinite(self.high) else math.inf)
        span = self.high - self.low if math.isfinite(self.high - self.low) else 1.0
        eps = 1e-9 * span
        return (self.low + eps if math.isfinite(self.low) else self.low,
                self.high - eps if math.isfinite(self.high) else self.high)


def value_of(p: Params, name: str) -> float:
    """The current value of a fittable name in ``p``."""
    if name in SCALAR_RANGES:
        return float(getattr(p, name))
    key = EXCITATION_NAMES[name][0]
    return float(params_to_flat(p)[key])


def parse_free(spec: str | Sequence[str], base: Params) -> tuple[FreeParameter, ...]:
    """``k1,c2,mu_s`` -> the free parameters, checked.

    Raises
    ------
    ConfigError
        An empty list, a repeated, unknown or read-only name.
    """
    names = [n.strip() for n in (spec.split(",") if isinstance(spec, str) else spec)]
    names = [n for n in names if n]
    if not names:
        raise ConfigError("--fit needs at least one parameter name, e.g. --fit k1,c2,mu_s,mu_k")
    out = []
    for name in names:
        if name in READ_ONLY:
            raise ConfigError(f"parameter {name!r} is read-only for a fit: {READ_ONLY[name]}")
        if name not in FITTABLE:
            raise ConfigError(f"unknown parameter {name!r}; fittable: {', '.join(FITTABLE)}")
        if name in (f.name for f in out):
            raise ConfigError(f"parameter {name!r} is given twice in --fit")
        if name in SCALAR_RANGES:
            low, high, _inclusive, _what = SCALAR_RANGES[name]
        else:
            low, high = _EXCITATION_RANGE[name.rsplit("_", 1)[-1]]
        log = low == 0.0 and high == math.inf and value_of(base, name) > 0.0
        out.append(FreeParameter(name, low, high, log))
    return tuple(out)


def candidate(base: Params, free: Sequence[FreeParameter], theta: np.ndarray) -> Params:
    """``base`` with the free parameters at ``theta`` (optimizer coordinates).

    mu_k is held at or below mu_s (the model requires it): a candidate with mu_k > mu_s takes
    mu_k = mu_s. Raises ConfigError for a candidate the model refuses otherwise.
    """
    scalars: dict[str, float] = {}
    excitation: dict[str, float] = {}
    for f, th in zip(free, theta):
        v = f.to_value(float(th))
        (scalars if f.name in SCALAR_RANGES else excitation)[f.name] = v
    if "mu_k" in scalars or "mu_s" in scalars:
        mu_s = scalars.get("mu_s", base.mu_s)
        scalars["mu_k"] = min(scalars.get("mu_k", base.mu_k), mu_s)
    p = params_from_flat(scalars, base) if scalars else base
    return p.with_excitation(**excitation) if excitation else p
