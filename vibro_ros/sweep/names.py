"""Sweep parameter names: model parameters, aliases and derived parameters, their units and
ranges, and how a set of swept values changes a base parameter set (:func:`apply`)."""

from __future__ import annotations

import math

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import (EXCITATION_NAMES, EXCITATION_UNITS, MODEL_KEYS, SCALAR_RANGES, Params,
                                    params_from_flat, params_to_flat)

DIRECT = tuple(sorted(MODEL_KEYS - {"allow_unstable"}))
# alias -> (flat names it sets, factor). The excitation's are the model's code names
# (EXCITATION_NAMES: x_omega one axis, omega both), as in Params.with_excitation.
ALIASES: dict[str, tuple[tuple[str, ...], float]] = {
    **{name: (keys, 1.0) for name, keys in EXCITATION_NAMES.items()},
    "freq_hz": (("excitation.x.omega", "excitation.y.omega"), 2.0 * math.pi),
    "c": (("c1", "c2"), 1.0),
}
# Derived parameters, applied after the others: what they set.
DERIVED = {
    "phase_shift": ("excitation.y.phase",),
    "force": ("excitation.x.amplitude", "excitation.y.amplitude"),
    "force_angle": ("excitation.x.amplitude", "excitation.y.amplitude"),
}
UNITS = {**{name: EXCITATION_UNITS[name.rpartition("_")[2]] for name in EXCITATION_NAMES},
         "freq_hz": "Hz", "c": "N*s/m", "phase_shift": "rad", "force": "N",
         "force_angle": "rad", "k1": "N/m", "k2": "N/m", "c1": "N*s/m", "c2": "N*s/m",
         "m1": "kg", "foot_mass": "kg", "mu_s": "-", "mu_k": "-"}
NONNEGATIVE = {"omega", "freq_hz", "x_omega", "y_omega", "force", "excitation.x.omega",
               "excitation.y.omega", "c"}


def known_names() -> list[str]:
    return sorted(DIRECT) + sorted(ALIASES) + sorted(DERIVED)


def targets(name: str) -> tuple[str, ...]:
    """Flat parameter names that ``name`` sets; ConfigError for an unknown name."""
    if name in ALIASES:
        return ALIASES[name][0]
    if name in DERIVED:
        return DERIVED[name]
    if name in DIRECT:
        return (name,)
    raise ConfigError(f"unknown sweep parameter {name!r}; known: {', '.join(known_names())}")


def check_value(name: str, value: float) -> None:
    """A single value's own range (combinations are judged per lane)."""
    for target in (name,) + targets(name):
        if target in SCALAR_RANGES:
            lower, upper, inclusive, what = SCALAR_RANGES[target]
            if (value < lower if inclusive else value <= lower) or value >= upper:
                raise ConfigError(f"sweep parameter {name!r} = {value:g} is outside the range of "
                                  f"{target!r} ({what}): {'[' if inclusive else '('}{lower:g}, "
                                  f"{upper:g})")
    if (name in NONNEGATIVE or any(t in NONNEGATIVE for t in targets(name))) and value < 0:
        raise ConfigError(f"sweep parameter {name!r} = {value:g} must be >= 0")


def apply(base: Params, values: dict[str, float]) -> Params:
    """``base`` with the swept ``values`` (names as in :func:`known_names`); ConfigError if the
    combination is invalid."""
    flat: dict[str, float] = {}
    for name, v in values.items():
        if name in ALIASES:
            names, factor = ALIASES[name]
            flat.update({t: v * factor for t in names})
        elif name in DIRECT:
            flat[name] = v
    merged = {**params_to_flat(base), **flat}
    if "phase_shift" in values:
        flat["excitation.y.phase"] = merged["excitation.x.phase"] + values["phase_shift"]
    if "force" in values or "force_angle" in values:
        ax, ay = merged["excitation.x.amplitude"], merged["excitation.y.amplitude"]
        f = values.get("force", math.hypot(ax, ay))
        a = values.get("force_angle", math.atan2(ay, ax))
        flat["excitation.x.amplitude"] = f * math.cos(a)
        flat["excitation.y.amplitude"] = f * math.sin(a)
    return params_from_flat(flat, base)
