"""The sim's ROS parameters: one per model parameter, excitation entry and node setting.

Names are the flat scenario names (``m1``, ``excitation.x.amplitude``, ``physics_rate``), so a
scenario file is also a ``--params-file``. Descriptors carry the unit, the allowed range and
whether the parameter can change at run time: the excitation and the settings in
RUNTIME_SETTINGS can, the structural model parameters and the other settings are read-only
(changing them means a new model; restart the node). Every value is validated by the same
constructors as the headless tools (:class:`Params`, :class:`SimSettings`), so a refused set
carries their message naming the parameter and the value.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Iterable, Mapping

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.config import ROS_STANDARD_KEYS, Scenario, scenario_from_flat
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import (EXCITATION_FIELDS, EXCITATION_UNITS, SCALAR_RANGES,
                                    params_to_flat)

# Node settings that may change while the sim runs (the others fix rates, topics or files).
RUNTIME_SETTINGS = frozenset({"real_time_factor", "command_timeout", "max_force", "status_period"})
SETTING_INFO: dict[str, tuple[str, float, float]] = {
    # name: (description, lowest, highest); lower bounds marked (exclusive) are checked by
    # SimSettings, a FloatingPointRange being inclusive.
    "physics_rate": ("model steps per simulated second [Hz]", 10.0, 100000.0),
    "publish_rate": ("odom/contact/markers/clock rate in sim time [Hz], <= physics_rate "
                     "(exclusive 0)", 0.0, 100000.0),
    "real_time_factor": ("sim seconds per wall second; 0 = as fast as possible", 0.0, math.inf),
    "command_timeout": ("a wrench command older than this (sim time) drops to zero [s] "
                        "(exclusive 0)", 0.0, math.inf),
    "max_force": ("wrench commands with a larger planar force are rejected [N] (exclusive 0)",
                  0.0, math.inf),
    "status_period": ("wall seconds between one-line status logs; 0 = never [s]", 0.0, math.inf),
    "diagnostics_rate": ("diagnostics rate in wall time [Hz] (exclusive 0)", 0.0, 1000.0),
    "publish_clock": ("publish /clock (one sim per ROS domain should)", 0.0, 0.0),
    "record": ("MCAP bag directory recorded in-process; '' = off", 0.0, 0.0),
    "odom_frame_id": ("frame of the ground (odom's frame_id, the root of /tf)", 0.0, 0.0),
    "base_frame_id": ("frame of the body (odom's child_frame_id, the URDF's root link)", 0.0, 0.0),
    "frame_prefix": ("put before every frame name; default: the namespace ('robot1/' in "
                     "/robot1, '' at the root)", 0.0, 0.0),
}
STRING_SETTINGS = frozenset({"record", "odom_frame_id", "base_frame_id", "frame_prefix"})


def is_runtime(name: str) -> bool:
    """Whether parameter ``name`` may change while the node runs."""
    return name.startswith("excitation.") or name in RUNTIME_SETTINGS


def _descriptor(name: str, description: str, lower: float | None = None,
                upper: float | None = None) -> ParameterDescriptor:
    d = ParameterDescriptor(name=name, description=description, read_only=not is_runtime(name))
    if lower is not None:
        d.floating_point_range = [FloatingPointRange(from_value=lower, to_value=upper, step=0.0)]
    return d


def descriptors() -> dict[str, ParameterDescriptor]:
    """Descriptor of every sim parameter, by name."""
    out: dict[str, ParameterDescriptor] = {}
    for name, (lower, upper, inclusive, what) in SCALAR_RANGES.items():
        note = "" if inclusive else " (lower bound exclusive)"
        out[name] = _descriptor(name, f"{what}{note}", lower, upper)
    for axis, label in (("x", "forward (ROS x)"), ("y", "up (ROS z)")):
        for field in EXCITATION_FIELDS:
            name = f"excitation.{axis}.{field}"
            what = (f"built-in generator {label}: F = amplitude*sin(omega*t + phase) + offset; "
                    f"{field} [{EXCITATION_UNITS[field]}]")
            if field == "omega":
                out[name] = _descriptor(name, what, 0.0, math.inf)
            else:
                out[name] = _descriptor(name, what)
    out["allow_unstable"] = _descriptor(
        "allow_unstable", "run even if the rest state is not stable (explicit override)")
    for name, (what, lower, upper) in SETTING_INFO.items():
        if name == "publish_clock" or name in STRING_SETTINGS:
            out[name] = _descriptor(name, what)
        else:
            out[name] = _descriptor(name, what, lower, upper)
    return out


def scenario_defaults(scenario: Scenario) -> dict[str, Any]:
    """Flat name -> value of a scenario (model parameters and node settings)."""
    flat = params_to_flat(scenario.params)
    flat.update(dataclasses.asdict(scenario.settings))
    return flat


def declare(node: Node, defaults: Mapping[str, Any],
            overrides: dict[str, Parameter] | None = None) -> None:
    """Declare every sim parameter on ``node`` with ``defaults``; raise ConfigError.

    ``overrides`` (the node's parameter overrides from ``--params-file``/``-p``) get integer
    values of floating-point parameters converted (``k1: 10000`` in YAML is an integer), and
    names that are no sim parameter are refused so that a typo does not pass silently.
    """
    overrides = {} if overrides is None else overrides
    descs = descriptors()
    unknown = sorted(name for name in set(overrides) - set(descs) - ROS_STANDARD_KEYS
                     if not name.startswith("qos_overrides."))
    if unknown:
        raise ConfigError(f"unknown parameter(s) {unknown} for the sim; known: {sorted(descs)}")
    for name, value in defaults.items():
        override = overrides.get(name)
        if (override is not None and isinstance(value, float)
                and override.type_ == Parameter.Type.INTEGER):
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(override.value))
    for name, value in defaults.items():
        try:
            node.declare_parameter(name, value, descs[name])
        except InvalidParameterTypeException as exc:
            kind = type(value).__name__
            raise ConfigError(f"parameter {name!r} must be of type {kind} "
                              f"(default {value!r}): {exc}") from exc
        except InvalidParameterValueException as exc:
            raise ConfigError(f"parameter {name!r}: {exc}") from exc


def current(node: Node, names: Iterable[str]) -> dict[str, Any]:
    """Flat name -> current value of the parameters ``names``."""
    return {name: node.get_parameter(name).value for name in names}


def check(flat: Mapping[str, Any], source: str = "parameters") -> Scenario:
    """Build and validate a Scenario from flat values; raise ConfigError naming the value."""
    return scenario_from_flat(flat, source=source)


def check_change(flat: Mapping[str, Any],
                 changes: Iterable[Parameter]) -> tuple[Scenario | None, str]:
    """Validate a run-time change of ``flat``: (new Scenario, "") or (None, reason)."""
    updated = dict(flat)
    for p in changes:
        if p.name not in updated:
            return None, f"unknown parameter {p.name!r}"
        if not is_runtime(p.name):
            return None, f"parameter {p.name!r} is read-only while the sim runs (restart the node)"
        value = p.value
        if p.type_ == Parameter.Type.INTEGER and isinstance(updated[p.name], float):
            value = float(value)
        updated[p.name] = value
    try:
        return check(updated), ""
    except ConfigError as exc:
        return None, str(exc)
