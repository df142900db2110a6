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
from typing import Any, Callable, Iterable, Mapping, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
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
            given: Mapping[str, bool] | None = None) -> list[str]:
    """Declare every sim parameter on ``node`` with its descriptor and ``defaults``; raise
    ConfigError naming the parameter.

    rclpy gives each parameter the override the node was started with (``--params-file``,
    ``-p``, ``parameter_overrides``), as rcl read it. An integer for a floating-point
    parameter (``k1: 10000`` in YAML, ``-p m1:=30``) is taken as that float: each parameter
    is declared with a dynamic type, so rclpy takes any override, set to the value converted
    to the parameter's type where it is another, and then given its static descriptor (type,
    range, read-only: ``Node.set_descriptor``). ``given`` (from :func:`overrides_given`):
    the override names, True where given for this node alone; those that are no sim
    parameter are refused, those from shared wildcard sections returned, for one warning.
    """
    descs = descriptors()
    given = {} if given is None else given
    unknown = sorted(name for name in set(given) - set(descs) - ROS_STANDARD_KEYS
                     if not name.startswith("qos_overrides."))
    refused = [name for name in unknown if given[name]]
    if refused:
        raise ConfigError(f"unknown parameter(s) [{listing(refused)}] for the sim; known: "
                          f"[{listing(sorted(descs), len(descs))}]")
    for name, default in defaults.items():
        declare_typed(node, name, default, descs[name])
    return unknown


def declare_typed(node: Node, name: str, default: Any, desc: ParameterDescriptor) -> None:
    """Declare ``name`` on ``node`` with ``default`` and the static descriptor ``desc`` (its
    type from the default), the node's override converted to that type where rclpy typed it
    otherwise (an integer for a float, see :func:`declare`); ConfigError naming a wrong type
    or a value out of range. Call it before any set-parameters callback is registered."""
    if isinstance(default, list):
        default = [float(v) for v in default]
    static = _static_type(default)
    declared = node.declare_parameter(name, default, ParameterDescriptor(
        name=name, description=desc.description, dynamic_typing=True))
    value = _as_type(declared, static)
    if value is None:
        raise ConfigError(f"parameter {name!r} must be of type {type(default).__name__} "
                          f"(default {default!r}), got {declared.type_.name.lower()} "
                          f"{declared.value!r}")
    desc.name = name
    desc.type = static.value
    reason = refusal(value, desc, declaring=True)
    if reason:   # (judged here as rclpy would, for a message naming the range)
        raise ConfigError(reason)
    if value is not declared:   # (no callback is registered yet: nothing else runs)
        node.set_parameters([value])
    node.set_descriptor(name, desc)


def integers_as_floats(node: Node) -> Callable[[list[Parameter]], list[Parameter]]:
    """A pre-set callback for ``node``: an integer set on a floating-point parameter
    (``ros2 param set /drive x.amplitude 80``) becomes that float, as at declaration."""
    def coerce(changes: list[Parameter]) -> list[Parameter]:
        return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
                if p.type_ == Parameter.Type.INTEGER and node.has_parameter(p.name)
                and node.get_parameter(p.name).type_ == Parameter.Type.DOUBLE else p
                for p in changes]
    return coerce


def _static_type(default: Any) -> Parameter.Type:
    """The parameter type of a default (an empty list is a list of doubles: every list
    parameter of the sim is, where rclpy would type [] as a byte array)."""
    if isinstance(default, list) and not default:
        return Parameter.Type.DOUBLE_ARRAY
    return Parameter.Type.from_parameter_value(default)


def _as_type(declared: Parameter, static: Parameter.Type) -> Parameter | None:
    """``declared`` as a parameter of type ``static``: integers as floats, an empty or
    integer list as a list of doubles; None where it is of another type."""
    kind, value = declared.type_, declared.value
    if kind == static:
        return declared
    if static == Parameter.Type.DOUBLE and kind == Parameter.Type.INTEGER:
        return Parameter(declared.name, static, float(value))
    if static == Parameter.Type.DOUBLE_ARRAY and (
            kind == Parameter.Type.INTEGER_ARRAY or (kind == Parameter.Type.BYTE_ARRAY
                                                     and not value)):
        return Parameter(declared.name, static, [float(v) for v in value])
    return None


def refusal(p: Parameter, desc: ParameterDescriptor, declaring: bool = False) -> str:
    """Why rclpy refuses to set ``p`` under the descriptor ``desc`` ('' = it does not): the
    checks of rclpy's Node before any on-set callback (read-only, type, range, step), with
    the same arithmetic (``Node.PARAM_REL_TOL`` at a float range's ends). rclpy reports these
    refusals to the caller only, so the sim's pre-set callback judges the set here first,
    to count and log it; test_parameter_sets holds this to rclpy's own decisions.
    ``declaring``: the start-up value of a parameter being declared (read-only is no bar)."""
    if desc.read_only and not declaring:
        return f"parameter {p.name!r} is read-only while the sim runs (restart the node)"
    if not desc.dynamic_typing:
        if p.type_ == Parameter.Type.NOT_SET:
            return f"parameter {p.name!r} cannot be undeclared"
        if p.type_.value != desc.type:
            return (f"parameter {p.name!r} must be of type "
                    f"{Parameter.Type(desc.type).name.lower()}, got "
                    f"{p.type_.name.lower()} {p.value!r}")
    value = p.value
    if p.type_ == Parameter.Type.INTEGER and desc.integer_range:
        r = desc.integer_range[0]
        lower, upper = sorted((r.from_value, r.to_value))
        if value in (lower, upper):
            return ""
        if not lower < value < upper:
            return f"parameter {p.name!r} = {value!r} is out of its range [{lower}, {upper}]"
        if r.step and (value - lower) % r.step:
            return f"parameter {p.name!r} = {value!r} is not {lower} + a multiple of {r.step}"
    elif p.type_ == Parameter.Type.DOUBLE and desc.floating_point_range:
        r = desc.floating_point_range[0]
        lower, upper = sorted((r.from_value, r.to_value))
        if (math.isclose(value, lower, rel_tol=Node.PARAM_REL_TOL)
                or math.isclose(value, upper, rel_tol=Node.PARAM_REL_TOL)):
            return ""
        if not lower < value < upper:
            return f"parameter {p.name!r} = {value!r} is out of its range [{lower:g}, {upper:g}]"
        if r.step and not math.isclose(lower + round((value - lower) / r.step) * r.step, value,
                                       rel_tol=Node.PARAM_REL_TOL):
            return f"parameter {p.name!r} = {value!r} is not {lower:g} + a multiple of {r.step:g}"
    return ""


def overrides_given(node_fqn: str, argv: Sequence[str] | None = None,
                    parameter_overrides: Iterable[Parameter] | None = None,
                    ) -> tuple[dict[str, bool], list[str]]:
    """The names of the parameter overrides the node ``node_fqn`` was given, as rclpy applies
    them at declaration (rclpy does not publish its list; the files are read by the one
    params-file reader, vibro_ros.params_file: rcl's rules).

    ``argv``: the command line (``--ros-args`` ... ``-p [node:]name:=value``,
    ``--params-file FILE``), ``parameter_overrides``: the node's constructor argument.
    Returns (name -> True where given for this node alone: from ``-p``, the constructor, or a
    file's section whose key names the node, e.g. ``vibro_sim`` or ``/**/vibro_sim``; False
    from sections ending in a wildcard such as ``/**``, shared with other nodes), notes to
    log (a params file with no section for the node).
    """
    given: dict[str, bool] = {}
    notes: list[str] = []
    node_name = node_fqn.rsplit("/", 1)[-1]
    in_ros = False
    argv = list(argv or [])
    for i, arg in enumerate(argv):
        if arg in ("--ros-args", "--"):
            in_ros = arg == "--ros-args"
        elif in_ros and arg in ("-p", "--param") and i + 1 < len(argv):
            target, _, name = argv[i + 1].partition(":=")[0].rpartition(":")
            if not target or matches(target if target.startswith("/") else f"/{target}",
                                     node_fqn):
                given[name] = True
        elif in_ros and arg == "--params-file" and i + 1 < len(argv):
            try:
                sections = read_sections(argv[i + 1])
            except ConfigError:
                continue  # rcl accepted it (the node exists): nothing to add from it
            matched = [(name, params) for name, params in sections if matches(name, node_fqn)]
            for name, params in matched:
                own = name.rstrip("/").rsplit("/", 1)[-1] == node_name
                given.update({key: own or given.get(key, False) for key in params})
            if not matched:
                notes.append(f"params file {argv[i + 1]!r} has no section for {node_fqn} "
                             f"(sections: {listing(sorted({n for n, _ in sections}))}): it "
                             "sets nothing here")
    given.update({p.name: True for p in parameter_overrides or ()})
    return given, notes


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
