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
from pathlib import Path
from typing import Any, Iterable, Mapping

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from vibro_ros.config import MAX_STEPS, ROS_STANDARD_KEYS, Scenario, scenario_from_flat
from vibro_ros.exceptions import ConfigError
from vibro_ros.model.exciter import EXCITER_MODELS, UNBALANCED_RANGES
from vibro_ros.model.ground import MAX_INCLINE, MAX_ZONES
from vibro_ros.params_file import listing, matches, read_sections
from vibro_ros.model.params import (EXCITATION_FIELDS, EXCITATION_UNITS, SCALAR_RANGES,
                                    FORCE_LIMIT_WEIGHTS, force_limit, params_to_flat)

# Node settings that may change while the sim runs (the others fix rates, topics or files).
RUNTIME_SETTINGS = frozenset({"real_time_factor", "command_timeout", "max_force", "status_period",
                              "auto_reset", "step_periods"})
MIN_STATUS_PERIOD = 0.1       # [s] wall: a shorter status log period would flood the log
SETTING_INFO: dict[str, tuple[str, float, float]] = {
    # name: (description, lowest, highest); lower bounds marked (exclusive) are checked by
    # SimSettings, a FloatingPointRange being inclusive.
    "physics_rate": ("model steps per simulated second [Hz]", 10.0, 100000.0),
    "publish_rate": ("odom/contact/markers/clock rate in sim time [Hz] "
                     "(exclusive 0)", 0.0, 100000.0),
    "real_time_factor": ("sim seconds per wall second; 0 = as fast as possible (what the CPU "
                         "achieves beyond that is reported in diagnostics)", 0.0, 1e6),
    "command_timeout": ("a wrench command older than this (sim time) drops to zero [s] "
                        "(exclusive 0)", 0.0, math.inf),
    "max_force": ("wrench commands with a larger planar force are rejected [N] (exclusive 0; at "
                  "most force_limit = 1000 body weights)", 0.0, math.inf),
    "status_period": (f"wall seconds between one-line status logs; 0 = never, else >= "
                      f"{MIN_STATUS_PERIOD:g} [s]", 0.0, math.inf),
    "diagnostics_rate": ("diagnostics rate in wall time [Hz] (exclusive 0)", 0.0, 1000.0),
    "publish_clock": ("publish /clock (one sim per ROS domain should)", 0.0, 0.0),
    "record": ("MCAP bag directory recorded in-process; '' = off", 0.0, 0.0),
    "step_periods": ("physics periods one ~/step call advances a paused sim by (integer "
                     f"1..{MAX_STEPS})", 1.0, 0.0),
    "foxglove_port": ("TCP port of the live Foxglove WebSocket server; 0 = off", 0.0, 0.0),
    "foxglove_host": ("address the Foxglove server binds to (127.0.0.1 = this machine only)",
                      0.0, 0.0),
    "odom_frame_id": ("frame of the ground (odom's frame_id, the root of /tf)", 0.0, 0.0),
    "base_frame_id": ("frame of the body (odom's child_frame_id, the URDF's root link)", 0.0, 0.0),
    "frame_prefix": ("put before every frame name; default: the namespace ('robot1/' in "
                     "/robot1, '' at the root)", 0.0, 0.0),
    "auto_reset": ("after a model failure reset to rest and go on (counted in diagnostics); "
                   "false = keep publishing the last state until ~/reset", 0.0, 0.0),
}
UNBOUNDED = ("publish_clock", "record", "auto_reset", "odom_frame_id", "base_frame_id",
             "frame_prefix", "step_periods", "foxglove_port", "foxglove_host")   # no numeric range


def default_scenario_path() -> Path:
    """config/default.yaml from the package's share directory, else from the source tree."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
        try:
            shared = Path(get_package_share_directory("vibro_ros")) / "config" / "default.yaml"
            if shared.is_file():
                return shared
        except PackageNotFoundError:
            pass
    except ImportError:  # pragma: no cover
        pass
    return Path(__file__).resolve().parents[2] / "config" / "default.yaml"


def is_runtime(name: str) -> bool:
    """Whether parameter ``name`` may change while the node runs."""
    return name.startswith("excitation.") or name in RUNTIME_SETTINGS


# Constraints between parameters (checked by Params/SimSettings), as `ros2 param describe` shows
# them ("Additional constraints") and at the end of the description.
CONSTRAINTS = {"mu_k": "<= mu_s", "publish_rate": "<= physics_rate"}


def _descriptor(name: str, description: str, lower: float | None = None,
                upper: float | None = None) -> ParameterDescriptor:
    constraint = CONSTRAINTS.get(name, "")
    if constraint:
        description = f"{description}; {constraint}"
    d = ParameterDescriptor(name=name, description=description, read_only=not is_runtime(name),
                            additional_constraints=constraint)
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
    out["excitation.model"] = _descriptor(
        "excitation.model", f"the exciter: {' or '.join(EXCITER_MODELS)} (the ideal generator "
        "above, or the unbalanced rotors below, commanded on 'commands')")
    out["excitation.unbalanced.rotors"] = _descriptor(
        "excitation.unbalanced.rotors", "unbalanced exciter: 1 rotor, or 2 counter-rotating")
    for field, (lower, upper, inclusive, what) in UNBALANCED_RANGES.items():
        name = f"excitation.unbalanced.{field}"
        note = "" if inclusive else " (lower bound exclusive)"
        bounded = math.isfinite(lower) or math.isfinite(upper)
        out[name] = (_descriptor(name, f"unbalanced exciter: {what}{note}", lower, upper)
                     if bounded else _descriptor(name, f"unbalanced exciter: {what}"))
    out["ground.incline"] = _descriptor(
        "ground.incline", "slope of the ground, rising forward [rad] (bounds exclusive)",
        -MAX_INCLINE, MAX_INCLINE)
    out["ground.zones"] = _descriptor(
        "ground.zones", f"friction zones: [x_min, x_max, mu_s, mu_k, ...] along the ground "
        f"from the feet's start [m, m, -, -], increasing, not overlapping, at most {MAX_ZONES}")
    out["allow_unstable"] = _descriptor(
        "allow_unstable", "run even if the rest state is not stable (explicit override)")
    for name, (what, lower, upper) in SETTING_INFO.items():
        if name in UNBOUNDED:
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
    Besides the scenario's own checks: ``max_force`` within the model's force_limit and
    ``status_period`` 0 or at least MIN_STATUS_PERIOD."""
    scenario = scenario_from_flat(flat, source=source)
    settings, limit = scenario.settings, force_limit(scenario.params)
    if settings.max_force > limit:
        raise ConfigError(f"{source}: setting 'max_force' = {settings.max_force!r} N exceeds "
                          f"{limit:.6g} N ({FORCE_LIMIT_WEIGHTS:g} times the body's weight m1*g), more than the "
                          "model can integrate")
    if 0.0 < settings.status_period < MIN_STATUS_PERIOD:
        raise ConfigError(f"{source}: setting 'status_period' = {settings.status_period!r} s "
                          f"must be 0 (off) or >= {MIN_STATUS_PERIOD:g} s")
    return scenario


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
