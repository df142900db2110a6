"""The world of a fleet (vibro_ros.ros.fleet) for the standard simulation services: many
robots on the fleet's clock, robots spawned from scenario files into the running world and
deleted from it (SpawnEntity, DeleteEntity, GetSpawnables), the fleet node serving them all.

A spawned robot is a :class:`~vibro_ros.ros.sim_node.VibroSim` like the others: its scenario
file gives its parameters (the fleet's command-line params file does not apply to it; the
fleet's physics and publish rates, real-time factor and status period do), it lives in its
own namespace (``entity_namespace``, default ``/<name>``), starts at rest at its initial pose
on the fleet's current time and publishes at the fleet's next publish instant. Spawning and
deleting never change the other robots' motion or the clock: each robot steps on its own.
"""

from __future__ import annotations

import math
from pathlib import Path
from urllib.parse import unquote, urlparse

from rclpy.exceptions import InvalidNamespaceException
from rclpy.parameter import Parameter
from rclpy.validate_namespace import validate_namespace
from std_srvs.srv import Trigger

from vibro_ros.config import load_scenario
from vibro_ros.exceptions import VibroError
from vibro_ros.ros import parameters
from vibro_ros.ros.entities import WORLD_FRAMES, TOLERANCE
from vibro_ros.ros.fleet import MAX_ROBOTS, Fleet, robot_overrides
from vibro_ros.ros.sim_node import VibroSim
from vibro_ros.ros.standard import StandardServices, simulation_interfaces
from vibro_ros.ros.world import WorldState

SCENARIO_SUFFIXES = (".yaml", ".yml")
MAX_SCENARIO_BYTES = 1_000_000      # a scenario file is a few kB; refuse anything huge unread


def installed_scenarios() -> list[Path]:
    """The scenario files installed with vibro_ros (config/*.yaml of its share directory)."""
    return sorted(parameters.default_scenario_path().parent.glob("*.yaml"))


def describe(path: Path) -> str:
    """The first lines of comment of a scenario file, as one line."""
    lines = []
    for line in path.read_text(errors="replace").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def scenario_path(uri: str) -> Path:
    """The file a SpawnEntity uri names: ``file:///abs/x.yaml``, a path, or the bare name of
    an installed scenario (``massless``)."""
    parsed = urlparse(uri)
    if parsed.scheme == "file":
        return Path(unquote(parsed.path))
    path = Path(uri)
    if not path.suffix and "/" not in uri:
        return parameters.default_scenario_path().parent / f"{uri}.yaml"
    return path


class FleetWorld:
    """The world of ``fleet`` (see the module docstring)."""

    can_spawn = True

    def __init__(self, fleet: Fleet) -> None:
        self.fleet = fleet
        self.stopped = False

    @property
    def robots(self) -> dict:
        return self.fleet.entities

    def spawned(self, name: str) -> bool:
        return name in self.fleet.spawned

    def spawned_from(self, name: str) -> str:
        return self.fleet.spawned.get(name, "")

    # ------------------------------------------------------------------ state
    @property
    def state(self) -> WorldState:
        if not self.fleet.paused:
            return WorldState.PLAYING
        return WorldState.STOPPED if self.stopped else WorldState.PAUSED

    def play(self) -> None:
        self.stopped = False
        self.fleet.set_paused(False)

    def pause(self) -> None:
        self.fleet.set_paused(True)

    def stop(self) -> None:
        """Paused, every robot at rest at its initial pose, the spawned ones gone (a reset
        with SCOPE_ALL)."""
        self.fleet.set_paused(True)
        self.reset(spawned=True)
        self.stopped = True

    def reset(self, spawned: bool = False) -> None:
        """Every robot back to rest at its initial pose; ``spawned``: the spawned ones deleted."""
        if spawned:
            self.despawn()
        for robot in self.fleet.robots:
            robot.reset_callback(Trigger.Request(), Trigger.Response())

    def despawn(self) -> None:
        for name in list(self.fleet.spawned):
            self.delete(name)

    @property
    def steps(self) -> int:
        return self.fleet.steps

    def step_refusal(self) -> str:
        state = self.state
        if state == WorldState.PLAYING:
            return "the fleet is playing: pause it first"
        if state == WorldState.STOPPED:
            return "the fleet is stopped: set it playing (then pause it) first"
        return ""

    def step(self, count: int, deadline: float | None) -> int:
        start = self.fleet.steps
        self.fleet.advance_to(start + count, deadline)
        return self.fleet.steps - start

    # ------------------------------------------------------------------ spawning
    def spawnables(self) -> list[tuple[str, str]]:
        """(uri, description) of every installed scenario."""
        return [(path.resolve().as_uri(), describe(path)) for path in installed_scenarios()]

    def _name(self, request, codes) -> tuple[str, int, str]:
        """The new robot's entity name, or the result code and why not."""
        taken = self.fleet.entities
        name = request.name.strip("/")
        if name and not _valid_namespace("/" + name):
            return "", codes.NAME_INVALID, f"name {request.name!r} is not a valid ROS name"
        if name and name not in taken:
            return name, 0, ""
        if not request.allow_renaming:
            if not name:
                return "", codes.NAME_INVALID, "the name is empty and allow_renaming is false"
            return "", codes.NAME_NOT_UNIQUE, f"{name!r} is taken (allow_renaming is false)"
        stem = name or "robot"
        number = 1
        while f"{stem}{number}" in taken:
            number += 1
        return f"{stem}{number}", 0, ""

    def spawn(self, request, msg, response) -> tuple[int, str, str]:
        """SpawnEntity: (result code, message, entity name)."""
        codes, result = response, msg.Result
        fleet = self.fleet
        if len(fleet.robots) >= MAX_ROBOTS:
            return result.RESULT_OPERATION_FAILED, f"the fleet holds at most {MAX_ROBOTS} robots", ""
        if not request.uri:
            if request.resource_string:
                return (result.RESULT_FEATURE_UNSUPPORTED, "spawning from resource_string is not "
                        "supported: give the scenario file's uri (GetSpawnables)", "")
            return codes.NO_RESOURCE, "both uri and resource_string are empty", ""
        name, code, why = self._name(request, codes)
        if not name:
            return code, why, ""
        namespace = request.entity_namespace or f"/{name}"
        namespace = namespace if namespace.startswith("/") else f"/{namespace}"
        if not _valid_namespace(namespace):
            return codes.NAMESPACE_INVALID, f"namespace {namespace!r} is not a valid ROS namespace", ""
        used = {robot.get_namespace() for robot in fleet.robots}
        if namespace in used:
            return codes.NAMESPACE_INVALID, f"namespace {namespace!r} holds a robot already", ""
        pose = request.initial_pose
        error = _spawn_pose_error(pose.pose, pose.header.frame_id)
        if error:
            return codes.INVALID_POSE, error, ""
        path = scenario_path(request.uri)
        if path.suffix not in SCENARIO_SUFFIXES:
            return codes.UNSUPPORTED_FORMAT, (f"{request.uri!r}: a vibro_ros scenario is a YAML "
                                              "params file (.yaml)"), ""
        if not path.is_file():
            return result.RESULT_NOT_FOUND, f"no scenario file {str(path)!r}", ""
        if path.stat().st_size > MAX_SCENARIO_BYTES:
            return codes.RESOURCE_PARSE_ERROR, (f"{str(path)!r} is over {MAX_SCENARIO_BYTES} "
                                                "bytes: not a scenario file"), ""
        try:
            scenario = load_scenario(path, namespace=namespace)
            robot = VibroSim(scenario=scenario, run_timer=False, namespace=namespace,
                             in_fleet=True, context=fleet.context, use_global_arguments=False,
                             parameter_overrides=robot_overrides(self._shared()))
        except (VibroError, ValueError) as exc:
            return codes.RESOURCE_PARSE_ERROR, f"{str(path)!r}: {exc}", ""
        robot.loop.join(fleet.steps)
        robot.loop.origin = robot.loop.offset = pose.pose.position.x
        fleet.add(name, robot, spawned_from=str(path))
        if fleet.executor is not None:
            fleet.executor.add_node(robot)
        robot.get_logger().info(f"spawned as {name!r} from {path} at sim time "
                                f"{fleet.sim_time:.6f} s")
        return result.RESULT_OK, "", name

    def _shared(self) -> list[Parameter]:
        """What a spawned robot takes from the fleet, whatever its scenario says."""
        fleet = self.fleet
        return [Parameter("physics_rate", value=fleet.rate),
                Parameter("publish_rate", value=fleet.publish_rate),
                Parameter("real_time_factor", value=fleet.real_time_factor),
                Parameter("status_period", value=fleet.status_period)]

    def delete(self, name: str) -> bool:
        """DeleteEntity: remove robot ``name`` and destroy its node; False if there is none."""
        if name not in self.fleet.entities:
            return False
        robot = self.fleet.remove(name)
        if robot.executor is not None:
            robot.executor.remove_node(robot)
        robot.close()
        robot.destroy_node()
        self.fleet.get_logger().info(f"deleted {name!r} at sim time {self.fleet.sim_time:.6f} s")
        return True


def _valid_namespace(namespace: str) -> bool:
    try:
        return validate_namespace(namespace)
    except InvalidNamespaceException:
        return False


def _spawn_pose_error(pose, frame_id: str) -> str:
    p, q = pose.position, pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        return f"initial_pose is not finite: {values}"
    if frame_id not in WORLD_FRAMES:
        return f"frame {frame_id!r} is not known: a spawn pose is in the world frame ('')"
    if abs(p.y) > TOLERANCE or abs(p.z) > TOLERANCE:
        return "only position.x can be given: the robot starts at rest on the ground (y, z = 0)"
    if max(abs(q.x), abs(q.y), abs(q.z), abs(abs(q.w) - 1.0)) > TOLERANCE:
        return "the orientation must be the identity: the body does not rotate"
    return ""


def serve(fleet: Fleet, on_quit=None) -> StandardServices | None:
    """The standard services of ``fleet``'s world on the fleet node (None where
    simulation_interfaces is not installed)."""
    interfaces = simulation_interfaces()
    if interfaces is None:
        return None
    fleet.standard = StandardServices(fleet, FleetWorld(fleet), interfaces, on_quit=on_quit)
    return fleet.standard
