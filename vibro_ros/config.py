"""Scenario files: ROS 2 params-file YAML shared by the node and the headless tools.

Shape (what ``ros2 run ... --ros-args --params-file`` reads)::

    /**/vibro_sim:        # the sim in any namespace; also vibro_sim: or /**:
      ros__parameters:
        m1: 30.0
        excitation:
          x: {amplitude: 100.0, omega: 30.0, phase: 0.0, offset: 0.0}
        physics_rate: 1000.0

Model keys build :class:`~vibro_ros.model.params.Params`; the node's own keys build
:class:`SimSettings`. Anything else is an error, so a typo never passes silently.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from vibro_ros.exceptions import ConfigError
from vibro_ros.model.params import (FORCE_LIMIT_WEIGHTS, MODEL_KEYS, Params, force_limit,
                                    params_from_flat)
from vibro_ros.params_file import listing, node_parameters
from vibro_ros.sensors.params import DEFAULT_SENSORS, SENSOR_KEYS, SensorParams, sensors_from_flat

NODE_NAME = "vibro_sim"
# Most physics steps one stepping request may ask for (~/step's step_periods, StepSimulation,
# SimulateSteps): 1000 s of sim time at 1 kHz; a longer run is what playing is for.
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class Range:
    """The allowed values of a number: from ``lower`` to ``upper``, each end included unless
    its ``*_inclusive`` says not; ``integer``: whole numbers only."""

    lower: float
    upper: float
    lower_inclusive: bool = True
    integer: bool = False
    upper_inclusive: bool = True

    def contains(self, value: float) -> bool:
        """Whether ``value`` is inside (NaN never is)."""
        above = value >= self.lower if self.lower_inclusive else value > self.lower
        below = value <= self.upper if self.upper_inclusive else value < self.upper
        return above and below

    def text(self) -> str:
        """``[10, 100000]``, ``(0, 86400]``: the range as the docs write it."""
        low, high = "[" if self.lower_inclusive else "(", "]" if self.upper_inclusive else ")"
        return f"{low}{self.lower:g}, {self.upper:g}{high}"


MIN_STATUS_PERIOD = 0.1       # [s] wall: a shorter status log period would flood the log
# The node settings: name -> (description [unit], allowed range or None for a bool or a
# string). The one table behind SimSettings (the tools), the node's ROS parameter descriptors
# (ros/parameters.py) and docs/ros_interface.md's parameter table. Every bound is finite and
# one the node serves: rates whose timers exist (a period in int64 nanoseconds, at least a
# step), durations up to a day, a ~/step the executor finishes in seconds.
SETTING_INFO: dict[str, tuple[str, Range | None]] = {
    "physics_rate": ("model steps per second of sim time [Hz]", Range(10.0, 100000.0)),
    "publish_rate": ("rate of odom, contact, friction_state, contact_mode, robot_markers, "
                     "joint_states, /clock and /tf in sim time [Hz]", Range(0.001, 100000.0)),
    "real_time_factor": ("sim seconds per wall second; 0 = as fast as possible (what the CPU "
                         "achieves beyond that is reported in diagnostics)", Range(0.0, 1e6)),
    "publish_clock": ("publish /clock (one sim per ROS domain should)", None),
    "command_timeout": ("a wrench command older than this (sim time) drops to zero [s]",
                        Range(0.0, 86400.0, lower_inclusive=False)),
    "max_force": ("wrench commands with a larger planar force are rejected [N]",
                  Range(0.0, 1e9, lower_inclusive=False)),
    "excitation_lease": ("a set of the excitation holds this long (sim time) unless renewed, "
                         "then the generator goes off; 0 = no lease (ros/lease.py) [s]",
                         Range(0.0, 86400.0)),
    "status_period": (f"wall seconds between one-line status logs; 0 = never, else >= "
                      f"{MIN_STATUS_PERIOD:g} [s]", Range(0.0, 86400.0)),
    "diagnostics_rate": ("diagnostics rate in wall time [Hz]", Range(0.01, 1000.0)),
    "record": ("MCAP bag directory recorded in-process (docs/recording.md); '' = off", None),
    "odom_frame_id": ("frame of the ground (odom's frame_id, the root of /tf); a frame name: "
                      "non-empty, no leading '/', no spaces", None),
    "base_frame_id": ("frame of the body (odom's child_frame_id, the URDF's root link); a frame "
                      "name, not odom_frame_id", None),
    "frame_prefix": ("put before every frame name; default: the namespace ('robot1/' in "
                     "/robot1, '' at the root); no leading '/', no spaces", None),
    "auto_reset": ("after a model failure reset to rest and go on (counted in diagnostics); "
                   "false = keep publishing the last state until ~/reset", None),
    "step_periods": ("physics periods one ~/step call advances a paused sim by",
                     Range(1, MAX_STEPS, integer=True)),
    "foxglove_port": ("TCP port of the live Foxglove WebSocket server; 0 = off",
                      Range(0, 65535, integer=True)),
    "foxglove_host": ("address the Foxglove server binds to (127.0.0.1 = this machine only)",
                      None),
}
# Constraints between parameters (checked by Params, SimSettings and Scenario), as `ros2
# param describe` shows them ("Additional constraints") and the docs' table.
CONSTRAINTS = {"mu_k": "<= mu_s", "publish_rate": "<= physics_rate",
               "max_force": "<= force limit (FORCE_LIMIT_WEIGHTS * m1 * g)",
               "status_period": f"0 or >= {MIN_STATUS_PERIOD:g}"}


def _check_setting(name: str, value: Any) -> Any:
    """``value`` of setting ``name`` checked against SETTING_INFO (a float for a real range);
    ConfigError naming the setting, the value and the range."""
    what, allowed = SETTING_INFO[name]
    if allowed is None:
        return value
    if allowed.integer:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"setting {name!r} must be an integer in {allowed.text()}, "
                              f"got {value!r}")
    elif isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"setting {name!r} must be a finite number, got {value!r}")
    if not allowed.contains(value):
        raise ConfigError(f"setting {name!r} ({what}) = {value!r} is outside the allowed range "
                          f"{allowed.text()}")
    return value if allowed.integer else float(value)


@dataclass(frozen=True)
class SimSettings:
    """Settings of the real-time node (not of the physics); each one's meaning, unit and
    allowed range is in SETTING_INFO.

    physics_rate [Hz]: model steps per simulated second.
    publish_rate [Hz]: odometry/contact publishing rate in sim time.
    real_time_factor: sim seconds per wall second; 0 = as fast as possible.
    publish_clock: publish /clock so a stack can use_sim_time.
    command_timeout [s]: a wrench command older than this (sim time) is dropped.
    max_force [N]: wrench commands with a larger force magnitude are rejected.
    excitation_lease [s]: an excitation set holds this long (sim time) unless renewed (0: no
        lease; the speed controller holds one).
    status_period [s]: wall seconds between one-line status logs (0 = never).
    diagnostics_rate [Hz]: diagnostics publishing rate (wall time).
    record: path of an MCAP bag directory to record in-process ('' = off).
    odom_frame_id, base_frame_id: the frame names of the ground and the body (REP-105).
    frame_prefix: put before every frame name ('' here: the node derives it from its
        namespace, ``robot1/`` in /robot1, unless a parameter override sets it).
    auto_reset: after a model failure, reset to rest and go on (counted in diagnostics).
    step_periods: physics periods one ~/step call advances a paused sim by.
    foxglove_port: TCP port of the live Foxglove WebSocket server (0 = off).
    foxglove_host: the address it binds to (127.0.0.1: this machine only).
    """

    physics_rate: float = 1000.0
    publish_rate: float = 100.0
    real_time_factor: float = 1.0
    publish_clock: bool = True
    command_timeout: float = 0.5
    max_force: float = 1000.0
    excitation_lease: float = 0.0
    status_period: float = 5.0
    diagnostics_rate: float = 1.0
    record: str = ""
    odom_frame_id: str = "odom"
    base_frame_id: str = "base_link"
    frame_prefix: str = ""
    auto_reset: bool = False
    step_periods: int = 1
    foxglove_port: int = 0
    foxglove_host: str = "127.0.0.1"

    def __post_init__(self) -> None:
        for name in SETTING_INFO:
            object.__setattr__(self, name, _check_setting(name, getattr(self, name)))
        if self.publish_rate > self.physics_rate:
            raise ConfigError(f"setting 'publish_rate' = {self.publish_rate!r} exceeds "
                              f"'physics_rate' = {self.physics_rate!r}")
        if 0.0 < self.status_period < MIN_STATUS_PERIOD:
            raise ConfigError(f"setting 'status_period' = {self.status_period!r} s "
                              f"must be 0 (off) or >= {MIN_STATUS_PERIOD:g} s")
        for name in ("publish_clock", "auto_reset"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"setting {name!r} must be true or false, "
                                  f"got {getattr(self, name)!r}")
        if not isinstance(self.foxglove_host, str) or not self.foxglove_host:
            raise ConfigError(f"setting 'foxglove_host' must be an address, got {self.foxglove_host!r}")
        if not isinstance(self.record, str):
            raise ConfigError(f"setting 'record' must be a path string, got {self.record!r}")
        for name in ("odom_frame_id", "base_frame_id", "frame_prefix"):
            value = getattr(self, name)
            # tf2 refuses frame ids that start with '/' or hold spaces.
            if (not isinstance(value, str) or value.startswith("/") or any(c.isspace() for c in value)
                    or (name != "frame_prefix" and not value)):
                raise ConfigError(f"setting {name!r} must be a {'' if name == 'frame_prefix' else 'non-empty '}"
                                  f"frame name without a leading '/' or spaces, got {value!r}")
        if self.odom_frame_id == self.base_frame_id:
            raise ConfigError(f"settings 'odom_frame_id' and 'base_frame_id' are both {self.odom_frame_id!r}")


SETTINGS_KEYS = frozenset(f.name for f in dataclasses.fields(SimSettings))
# Parameters every rclpy node has; accepted in params files and ignored here.
ROS_STANDARD_KEYS = frozenset({"use_sim_time", "start_type_description_service"})


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario file: model parameters, node settings, where it came from and the
    robot's sensors (``sensors.*``, vibro_ros.sensors)."""

    params: Params
    settings: SimSettings
    source: str
    sensors: SensorParams = DEFAULT_SENSORS


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mapping -> dotted names, as ROS 2 maps YAML params to parameter names."""
    flat: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, f"{name}."))
        else:
            flat[name] = value
    return flat


def scenario_from_flat(flat: Mapping[str, Any], source: str = "<dict>") -> Scenario:
    """Split flat parameter names into model parameters and node settings."""
    unknown = sorted(set(flat) - MODEL_KEYS - SETTINGS_KEYS - SENSOR_KEYS - ROS_STANDARD_KEYS)
    if unknown:
        raise ConfigError(f"{source}: unknown parameter(s) [{listing(unknown)}]; model "
                          f"parameters are {listing(sorted(MODEL_KEYS), len(MODEL_KEYS))}, node "
                          f"settings {listing(sorted(SETTINGS_KEYS), len(SETTINGS_KEYS))}, "
                          "sensor parameters sensors.* (docs/ros_interface.md)")
    try:
        params = params_from_flat({k: v for k, v in flat.items() if k in MODEL_KEYS})
        settings = SimSettings(**{k: v for k, v in flat.items() if k in SETTINGS_KEYS})
        sensors = sensors_from_flat({k: v for k, v in flat.items() if k in SENSOR_KEYS})
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"{source}: {exc}") from exc
    limit = force_limit(params)
    if settings.max_force > limit:
        raise ConfigError(f"{source}: setting 'max_force' = {settings.max_force!r} N exceeds "
                          f"{limit:.6g} N ({FORCE_LIMIT_WEIGHTS:g} times the body's weight m1*g), "
                          "more than the model can integrate")
    return Scenario(params=params, settings=settings, source=source, sensors=sensors)


def load_scenario(path: str | Path, node_name: str = NODE_NAME, namespace: str = "") -> Scenario:
    """Load a ROS 2 params file as the node ``namespace/node_name`` would read it (typing and
    section matching as in vibro_ros.params_file); raise ConfigError naming the problem."""
    fqn = f"{namespace.rstrip('/')}/{node_name}" if namespace else f"/{node_name}"
    return scenario_from_flat(node_parameters(path, fqn), source=str(path))
