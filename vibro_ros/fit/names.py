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
# The unbalanced exciter's device data a fit may estimate (code name -> flat key): the
# rotors' unbalance m*e, the line of their force, the motor's time constant. Its speed limits
# and start command are settings, not properties to estimate.
UNBALANCED = {"unbalance": "excitation.unbalanced.unbalance",
              "direction": "excitation.unbalanced.direction",
              "time_constant": "excitation.unbalanced.time_constant"}
FITTABLE = tuple([n for n in SCALAR_RANGES if n not in READ_ONLY]
                 + [n for n in EXCITATION_NAMES if n not in READ_ONLY] + list(UNBALANCED))
# Excitation entries have no range of their own: amplitudes and offsets are bounded by the
# model's force limit when the candidate is built; phases are periodic.
_EXCITATION_RANGE = {"amplitude": (-math.inf, math.inf), "offset": (-math.inf, math.inf),
                     "phase": (-2 * math.pi, 4 * math.pi)}


SEARCH_FACTOR = 10.0   # a logarithmic coordinate is searched within this factor of its start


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
    box : tuple of float
        The search box in the optimizer's coordinate: the range, and for a logarithmic
        coordinate within a factor SEARCH_FACTOR of the start (a real robot's parameter a
        factor of ten off the scenario's is a different robot; a step that far also takes the
        model where it needs thousands of sub-steps per period).
    ratio_of : str
        For ``mu_k`` fitted together with ``mu_s``: the coordinate is ln(mu_k / mu_s) <= 0, so
        that every candidate keeps mu_k <= mu_s as the model requires ('' otherwise).
    """

    name: str
    low: float
    high: float
    log: bool
    box: tuple = (-math.inf, math.inf)
    ratio_of: str = ""

    def to_theta(self, value: float) -> float:
        """The coordinate of a value (of the ratio for ``ratio_of``)."""
        return math.log(value) if self.log else value

    def to_value(self, theta: float) -> float:
        """The value of a coordinate (of the ratio for ``ratio_of``)."""
        return math.exp(theta) if self.log else theta

    def theta_bounds(self) -> tuple[float, float]:
        """The search box in the optimizer's coordinate."""
        return self.box


def value_of(p: Params, name: str) -> float:
    """The current value of a fittable name in ``p``."""
    if name in SCALAR_RANGES:
        return float(getattr(p, name))
    key = UNBALANCED.get(name) or EXCITATION_NAMES[name][0]
    return float(params_to_flat(p)[key])


def _box(low: float, high: float, log: bool, start: float) -> tuple[float, float]:
    if log:
        c, w = math.log(start), math.log(SEARCH_FACTOR)
        return (c - w, min(c + w, math.log(high)) if math.isfinite(high) else c + w)
    span = high - low if math.isfinite(high - low) else 1.0
    eps = 1e-9 * span
    return (low + eps if math.isfinite(low) else low, high - eps if math.isfinite(high) else high)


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
        elif name in UNBALANCED:
            from vibro_ros.model.exciter import UNBALANCED_RANGES
            low, high, _inclusive, _what = UNBALANCED_RANGES[name]
        else:
            low, high = _EXCITATION_RANGE[name.rsplit("_", 1)[-1]]
        start = value_of(base, name)
        # A positive range reaching far above the start (1e10 N/m for a stiffness): logarithms.
        log = low == 0.0 and start > 0.0 and high >= 100.0 * start
        if name == "mu_k" and "mu_s" in names:
            ratio = start / base.mu_s
            c, w = math.log(ratio), math.log(SEARCH_FACTOR)
            out.append(FreeParameter(name, low, high, True, (c - w, 0.0), "mu_s"))
            continue
        out.append(FreeParameter(name, low, high, log, _box(low, high, log, start)))
    return tuple(out)


def transform(free: Sequence[FreeParameter]) -> np.ndarray:
    """A with phi = A @ theta, phi_j the coordinate of parameter j's *value* (ln mu_k =
    ln mu_s + ln(mu_k/mu_s) for a ratio coordinate; identity otherwise)."""
    A = np.eye(len(free))
    names = [f.name for f in free]
    for j, f in enumerate(free):
        if f.ratio_of:
            A[j, names.index(f.ratio_of)] = 1.0
    return A


def theta_of(base: Params, free: Sequence[FreeParameter]) -> np.ndarray:
    """The optimizer's coordinates of ``base``'s values."""
    phi = np.array([f.to_theta(value_of(base, f.name)) for f in free])
    return np.linalg.solve(transform(free), phi)


def values_of(free: Sequence[FreeParameter], theta: np.ndarray) -> list[float]:
    """The parameters' values at ``theta``."""
    phi = transform(free) @ np.asarray(theta, dtype=float)
    return [f.to_value(float(v)) for f, v in zip(free, phi)]


def candidate(base: Params, free: Sequence[FreeParameter], theta: np.ndarray) -> Params:
    """``base`` with the free parameters at ``theta`` (optimizer coordinates).

    Raises ConfigError for a candidate the model refuses.
    """
    scalars: dict[str, float] = {}
    excitation: dict[str, float] = {}
    for f, v in zip(free, values_of(free, theta)):
        if f.name in UNBALANCED:
            scalars[UNBALANCED[f.name]] = v   # a flat key, as params_from_flat takes it
        else:
            (scalars if f.name in SCALAR_RANGES else excitation)[f.name] = v
    if "mu_s" in scalars and "mu_k" not in scalars:
        scalars["mu_k"] = min(base.mu_k, scalars["mu_s"])   # mu_s fitted alone pulls mu_k down
    if "mu_k" in scalars and "mu_s" not in scalars:
        scalars["mu_k"] = min(scalars["mu_k"], base.mu_s)
    p = params_from_flat(scalars, base) if scalars else base
    return p.with_excitation(**excitation) if excitation else p
