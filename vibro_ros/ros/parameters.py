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
import sys
from pathlib import Path
from typing import Any, Iterable, Mapping

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.config import (CONSTRAINTS, ROS_STANDARD_KEYS, SETTING_INFO, Range,
                              Scenario, scenario_from_flat)
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.exciter import EXCITER_MODELS, UNBALANCED_RANGES
from vibro_ros.model.ground import MAX_INCLINE, MAX_ZONES
from vibro_ros.params_file import listing, matches, read_sections
from vibro_ros.model.params import (EXCITATION_FIELDS, EXCITATION_RANGES, EXCITATION_UNITS,
                                    SCALAR_RANGES, params_to_flat)
from vibro_ros.sensors.params import RUNTIME_KEYS as SENSOR_RUNTIME_KEYS
from vibro_ros.sensors.params import SPECS as SENSOR_SPECS
from vibro_ros.sensors.params import sensors_to_flat

# Node settings that may change while the sim runs (the others fix rates, topics or files).
RUNTIME_SETTINGS = frozenset({"real_time_factor", "command_timeout", "max_force", "status_period",
                              "auto_reset", "step_periods", "excitation_lease"})


def default_scenario_path() -> Path:
    """config/default.yaml of vibro_ros: from its share directory in the ament index
    (AMENT_PREFIX_PATH), else from the install it was imported from (a colcon or pip prefix's
    share/vibro_ros, the interpreter's prefix) or its source tree, so that plain ``pytest``
    in a user's package finds it without a sourced workspace. ConfigError (one line: what to
    set) where none is there."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            shared = Path(get_package_share_directory("vibro_ros")) / "config" / "default.yaml"
            if shared.is_file():
                return shared
        except (PackageNotFoundError, OSError):   # OSError: AMENT_PREFIX_PATH is not set
            pass
    except ImportError:  # pragma: no cover
        pass
    here = Path(__file__).resolve()
    tree = here.parents[2]   # the source tree (an editable install)
    candidates = [tree / "config" / "default.yaml"] if (tree / "package.xml").is_file() else []
    # <prefix>/lib/pythonX.Y/site-packages/vibro_ros/ros/parameters.py -> <prefix>/share
    candidates += [parent / "share" / "vibro_ros" / "config" / "default.yaml"
                   for parent in here.parents]
    candidates.append(Path(sys.prefix) / "share" / "vibro_ros" / "config" / "default.yaml")
    for path in candidates:
        if path.is_file():
            return path
    raise ConfigError("vibro_ros's config/default.yaml is in none of its install's share "
                      "directories: set AMENT_PREFIX_PATH to the prefix that holds "
                      "share/vibro_ros (source install/setup.bash), or pass a scenario file")


def is_runtime(name: str) -> bool:
    """Whether parameter ``name`` may change while the node runs."""
    return name.startswith("excitation.") or name in RUNTIME_SETTINGS or name in SENSOR_RUNTIME_KEYS


def _descriptor(name: str, description: str, allowed: Range | None = None) -> ParameterDescriptor:
    constraint = CONSTRAINTS.get(name, "")
    if allowed is not None and not (allowed.lower_inclusive and allowed.upper_inclusive):
        ends = [end for end, inclusive in (("lower", allowed.lower_inclusive),
                                           ("upper", allowed.upper_inclusive)) if not inclusive]
        description = f"{description} ({' and '.join(ends)} bound exclusive)"
    if constraint:
        description = f"{description}; {constraint}"
    d = ParameterDescriptor(name=name, description=description, read_only=not is_runtime(name),
                            additional_constraints=constraint)
    if allowed is not None and allowed.integer:
        d.integer_range = [IntegerRange(from_value=int(allowed.lower), to_value=int(allowed.upper),
                                        step=1)]
    elif allowed is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(allowed.lower),
                                                     to_value=float(allowed.upper), step=0.0)]
    return d


def parameter_ranges() -> dict[str, tuple[str, Range | None]]:
    """Every sim parameter: name -> (description [unit], allowed range or None), made from
    the model's SCALAR_RANGES and EXCITATION_RANGES and the settings' SETTING_INFO: the one
    source of the node's descriptors and of docs/ros_interface.md's table. A model range's
    upper bound is excluded by Params; a ROS range, inclusive, shows it as it is."""
    out: dict[str, tuple[str, Range | None]] = {}
    for name, (lower, upper, inclusive, what) in SCALAR_RANGES.items():
        out[name] = (what, Range(lower, upper, inclusive, upper_inclusive=False))
    for axis, label in (("x", "forward (ROS x)"), ("y", "up (ROS z)")):
        for field in EXCITATION_FIELDS:
            what = (f"built-in generator {label}: F = amplitude*sin(omega*t + phase) + offset; "
                    f"{field} [{EXCITATION_UNITS[field]}]")
            bounds = EXCITATION_RANGES.get(field)
            out[f"excitation.{axis}.{field}"] = (what, None if bounds is None else Range(*bounds))
    out["excitation.model"] = (f"the exciter: {' or '.join(EXCITER_MODELS)} (the ideal generator "
                               "above, or the unbalanced rotors below, commanded on 'commands')",
                               None)
    out["excitation.unbalanced.rotors"] = ("unbalanced exciter: 1 rotor, or 2 counter-rotating",
                                           None)
    for field, (lower, upper, inclusive, what) in UNBALANCED_RANGES.items():
        # (exciter.py: the upper bound excluded, but direction's [-pi, pi])
        out[f"excitation.unbalanced.{field}"] = (
            f"unbalanced exciter: {what}",
            Range(lower, upper, inclusive, upper_inclusive=field == "direction"))
    out["ground.incline"] = ("slope of the ground, rising forward [rad]",
                             Range(-MAX_INCLINE, MAX_INCLINE, False, upper_inclusive=False))
    out["ground.zones"] = (f"friction zones: [x_min, x_max, mu_s, mu_k, ...] along the ground from "
                           f"the feet's start [m, m, -, -], increasing, not overlapping, at most "
                           f"{MAX_ZONES}", None)
    out["allow_unstable"] = ("run even if the rest state is not stable (explicit override)", None)
    out.update(SETTING_INFO)
    for name, spec in SENSOR_SPECS.items():   # the robot's sensors (vibro_ros.sensors.params)
        out[name] = (spec.what, Range(spec.lower, spec.upper, spec.inclusive,
                                      integer=type(spec.default) is int)
                     if spec.bounded else None)
    return out


def descriptors() -> dict[str, ParameterDescriptor]:
    """Descriptor of every sim parameter, by name."""
    return {name: _descriptor(name, what, allowed)
            for name, (what, allowed) in parameter_ranges().items()}


def scenario_defaults(scenario: Scenario) -> dict[str, Any]:
    """Flat name -> value of a scenario (model parameters and node settings)."""
    flat = params_to_flat(scenario.params)
    flat.update(dataclasses.asdict(scenario.settings))
    flat.update(sensors_to_flat(scenario.sensors))
    return flat


def declare(node: Node, defaults: Mapping[str, Any],
            overrides: dict[str, Parameter] | None = None,
            own: set[str] | None = None) -> list[str]:
    """Declare every sim parameter on ``node`` with ``defaults``; raise ConfigError.

    ``overrides`` (the node's parameter overrides from ``--params-file``/``-p``) get integer
    values of floating-point parameters converted (``k1: 10000`` in YAML is an integer). Names
    that are no sim parameter are refused when given for this node alone (``own``: from a
    section naming the node or from ``-p``; None = every override), so that a typo does not
    pass silently; names from shared wildcard sections are returned, for one warning.
    """
    overrides = {} if overrides is None else overrides
    descs = descriptors()
    unknown = sorted(name for name in set(overrides) - set(descs) - ROS_STANDARD_KEYS
                     if not name.startswith("qos_overrides."))
    refused = [name for name in unknown if own is None or name in own]
    if refused:
        raise ConfigError(f"unknown parameter(s) [{listing(refused)}] for the sim; known: "
                          f"[{listing(sorted(descs), len(descs))}]")
    for name, value in defaults.items():
        override = overrides.get(name)
        if (override is not None and isinstance(value, float)
                and override.type_ == Parameter.Type.INTEGER):
            overrides[name] = Parameter(name, Parameter.Type.DOUBLE, float(override.value))
    for name, value in defaults.items():
        try:
            if isinstance(value, list):
                _declare_list(node, name, [float(v) for v in value], descs[name])
                continue
            node.declare_parameter(name, value, descs[name])
        except InvalidParameterTypeException as exc:
            kind = type(value).__name__
            raise ConfigError(f"parameter {name!r} must be of type {kind} "
                              f"(default {value!r}): {exc}") from exc
        except InvalidParameterValueException as exc:
            raise ConfigError(f"parameter {name!r}: {exc}") from exc
    return unknown


def _declare_list(node: Node, name: str, value: list[float], desc: ParameterDescriptor) -> None:
    """Declare a list of doubles: rclpy types an empty default ([]) as a byte array, so the
    type is declared first and the default set while the parameter is still writable."""
    writable = ParameterDescriptor(name=name, description=desc.description,
                                   type=Parameter.Type.DOUBLE_ARRAY.value)
    declared = node.declare_parameter(name, Parameter.Type.DOUBLE_ARRAY, writable)
    if declared.type_ == Parameter.Type.NOT_SET:   # no override: the default
        Node.set_parameters(node, [Parameter(name, Parameter.Type.DOUBLE_ARRAY, value)])
    desc.type = Parameter.Type.DOUBLE_ARRAY.value
    node.set_descriptor(name, desc)


def override_sources(argv: list[str], node_fqn: str) -> tuple[set[str], list[str]]:
    """Which overrides on the command line ``argv`` are for the node ``node_fqn`` alone.

    Returns (names from ``-p`` and from sections whose key names the node, e.g.
    ``vibro_sim`` or ``/**/vibro_sim``; notes to log, e.g. a params file with no section for
    the node). Sections ending in a wildcard (``/**``) are shared with other nodes. The
    files are read by the one params-file reader (vibro_ros.params_file: rcl's rules).
    """
    own: set[str] = set()
    notes: list[str] = []
    node_name = node_fqn.rsplit("/", 1)[-1]
    in_ros = False
    for i, arg in enumerate(argv):
        if arg in ("--ros-args", "--"):
            in_ros = arg == "--ros-args"
        elif in_ros and arg in ("-p", "--param") and i + 1 < len(argv):
            rule = argv[i + 1].partition(":=")[0]
            own.add(rule.rpartition(":")[2])
        elif in_ros and arg == "--params-file" and i + 1 < len(argv):
            try:
                sections = read_sections(argv[i + 1])
            except ConfigError:
                continue  # rcl accepted it (the node exists): nothing to add from it
            matched = [(name, params) for name, params in sections if matches(name, node_fqn)]
            for name, params in matched:
                if name.rstrip("/").rsplit("/", 1)[-1] == node_name:
                    own.update(params)
            if not matched:
                notes.append(f"params file {argv[i + 1]!r} has no section for {node_fqn} "
                             f"(sections: {listing(sorted({n for n, _ in sections}))}): it "
                             "sets nothing here")
    return own, notes


def current(node: Node, names: Iterable[str]) -> dict[str, Any]:
    """Flat name -> current value of the parameters ``names``."""
    return {name: node.get_parameter(name).value for name in names}


def check(flat: Mapping[str, Any], source: str = "parameters") -> Scenario:
    """Build and validate a Scenario from flat values; raise ConfigError naming the value.
    The same checks as the tools' load_scenario (config.scenario_from_flat)."""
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
