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
from vibro_ros.model.params import MODEL_KEYS, Params, params_from_flat
from vibro_ros.params_file import listing, node_parameters

NODE_NAME = "vibro_sim"
# Most physics steps one stepping request may ask for (~/step's step_periods, StepSimulation,
# SimulateSteps): 1000 s of sim time at 1 kHz; a longer run is what playing is for.
MAX_STEPS = 1_000_000


@dataclass(frozen=True)
class SimSettings:
    """Settings of the real-time node (not of the physics).

    physics_rate [Hz]: model steps per simulated second.
    publish_rate [Hz]: odometry/contact publishing rate in sim time.
    real_time_factor: sim seconds per wall second; 0 = as fast as possible.
    publish_clock: publish /clock so a stack can use_sim_time.
    command_timeout [s]: a wrench command older than this (sim time) is dropped.
    max_force [N]: wrench commands with a larger force magnitude are rejected.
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
        positive = ("physics_rate", "publish_rate", "command_timeout", "max_force", "diagnostics_rate")
        for name in positive + ("real_time_factor", "status_period"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"setting {name!r} must be a finite number, got {value!r}")
            if value < 0 or (name in positive and value == 0):
                raise ConfigError(f"setting {name!r} = {value!r} must be "
                                  f"{'> 0' if name in positive else '>= 0'}")
            object.__setattr__(self, name, float(value))
        if self.publish_rate > self.physics_rate:
            raise ConfigError(f"setting 'publish_rate' = {self.publish_rate!r} exceeds "
                              f"'physics_rate' = {self.physics_rate!r}")
        if not isinstance(self.publish_clock, bool):
            raise ConfigError(f"setting 'publish_clock' must be true or false, got {self.publish_clock!r}")
        if (isinstance(self.step_periods, bool) or not isinstance(self.step_periods, int)
                or not 1 <= self.step_periods <= MAX_STEPS):
            raise ConfigError(f"setting 'step_periods' must be an integer 1..{MAX_STEPS}, "
                              f"got {self.step_periods!r}")
        if (isinstance(self.foxglove_port, bool) or not isinstance(self.foxglove_port, int)
                or not 0 <= self.foxglove_port <= 65535):
            raise ConfigError(f"setting 'foxglove_port' must be a TCP port 0..65535 (0 = off), "
                              f"got {self.foxglove_port!r}")
        if not isinstance(self.foxglove_host, str) or not self.foxglove_host:
            raise ConfigError(f"setting 'foxglove_host' must be an address, got {self.foxglove_host!r}")
        if not isinstance(self.auto_reset, bool):
            raise ConfigError(f"setting 'auto_reset' must be true or false, got {self.auto_reset!r}")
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
    """A loaded scenario file: model parameters, node settings and where it came from."""

    params: Params
    settings: SimSettings
    source: str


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
    unknown = sorted(set(flat) - MODEL_KEYS - SETTINGS_KEYS - ROS_STANDARD_KEYS)
    if unknown:
        raise ConfigError(f"{source}: unknown parameter(s) [{listing(unknown)}]; model "
                          f"parameters are {listing(sorted(MODEL_KEYS), len(MODEL_KEYS))}, node "
                          f"settings {listing(sorted(SETTINGS_KEYS), len(SETTINGS_KEYS))}")
    try:
        params = params_from_flat({k: v for k, v in flat.items() if k in MODEL_KEYS})
        settings = SimSettings(**{k: v for k, v in flat.items() if k in SETTINGS_KEYS})
    except (ConfigError, TypeError) as exc:
        raise ConfigError(f"{source}: {exc}") from exc
    return Scenario(params=params, settings=settings, source=source)


def load_scenario(path: str | Path, node_name: str = NODE_NAME, namespace: str = "") -> Scenario:
    """Load a ROS 2 params file as the node ``namespace/node_name`` would read it (typing and
    section matching as in vibro_ros.params_file); raise ConfigError naming the problem."""
    fqn = f"{namespace.rstrip('/')}/{node_name}" if namespace else f"/{node_name}"
    return scenario_from_flat(node_parameters(path, fqn), source=str(path))
