"""Launch the vibro_ros sim, optionally with the example driver and the recorder (full ROS 2
installs: ``ros2 launch vibro_ros sim.launch.py``).

Arguments::

    scenario:=PATH      params file for the sim (default: the installed config/default.yaml)
    namespace:=NS       namespace of every node (default: none; ``robot1`` = ``/robot1``);
                        frames get it as prefix
    drive:=true         also start the example driver on sim time; the sim's built-in
                        generator is then switched off, so the driver alone walks the robot
    record:=DIR         also record the sim's topics from the graph into the bag DIR
    real_time_factor:=F sim seconds per wall second (default: the scenario's)

    ros2 launch vibro_ros sim.launch.py namespace:=robot1 drive:=true record:=runs/run1

A bad argument value ends the launch before any node starts, with one line naming it and
exit status 1. When the sim exits the launch shuts down; when any node exits with a status
other than 0 (a refused parameter, a bag that could not be written), the launch says which
and its own exit status is 1, so scripts and CI see the failure.
"""

from functools import partial
from pathlib import Path

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, RegisterEventHandler, Shutdown
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

NO_GENERATOR = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}
TRUE, FALSE = ("true", "1", "yes", "on"), ("false", "0", "no", "off", "")


class LaunchArgumentError(ValueError):
    """A launch argument's value cannot work (launch prints the message, exits 1)."""


class NodeFailed(RuntimeError):
    """A node exited with a status other than 0 (launch prints the message, exits 1)."""


def namespace_of(text: str) -> str:
    """The absolute namespace for ``namespace:=`` (``robot1`` and ``/robot1/`` are
    ``/robot1``; '' and ``/`` are the root, returned as ''), as launch_ros resolves a node's."""
    parts = [part for part in text.strip().split("/") if part]
    return "/" + "/".join(parts) if parts else ""


def flag(name: str, text: str) -> bool:
    value = text.strip().lower()
    if value not in TRUE + FALSE:
        raise LaunchArgumentError(f"{name}:={text!r} must be true or false")
    return value in TRUE


def arguments(value: dict[str, str]) -> dict:
    """The launch arguments checked and normalised; LaunchArgumentError naming a bad one."""
    scenario = Path(value["scenario"]).expanduser()
    if not scenario.is_file():
        raise LaunchArgumentError(f"scenario:={value['scenario']!r}: no such file (a params "
                                  "file, e.g. the package's config/default.yaml)")
    rtf = value["real_time_factor"].strip()
    if rtf:
        try:
            rtf = float(rtf)
        except ValueError:
            raise LaunchArgumentError(f"real_time_factor:={value['real_time_factor']!r} must "
                                      "be a number (0 = as fast as possible)") from None
    record = value["record"].strip()
    return {"scenario": str(scenario.resolve()), "namespace": namespace_of(value["namespace"]),
            "drive": flag("drive", value["drive"]), "real_time_factor": rtf,
            "record": str(Path(record).expanduser().resolve()) if record else ""}


def _exited(event, context, ends_launch: bool = False):
    """A node's exit: a status other than 0 fails the launch; the sim's exit ends it."""
    if event.returncode != 0:
        raise NodeFailed(f"{event.process_name} exited with status {event.returncode} (its "
                         "error is above): the launch fails")
    return [Shutdown(reason=f"{event.process_name} exited")] if ends_launch else None


def _nodes(context):
    """The nodes for the arguments' values (read once, at launch)."""
    value = arguments({name: LaunchConfiguration(name).perform(context)
                       for name in ("scenario", "namespace", "drive", "record",
                                    "real_time_factor")})
    overrides = dict(NO_GENERATOR) if value["drive"] else {}
    if value["real_time_factor"] != "":
        overrides["real_time_factor"] = value["real_time_factor"]
    namespace = value["namespace"]
    # (the overrides go in even when empty: launch_ros writes ``ros__parameters: {}`` for them,
    # which the sim accepts as rcl does)
    nodes = [Node(package="vibro_ros", executable="sim", name="vibro_sim", namespace=namespace,
                  parameters=[value["scenario"], overrides], output="screen")]
    if value["drive"]:
        nodes.append(Node(package="vibro_ros", executable="drive", namespace=namespace,
                          parameters=[{"use_sim_time": True}], output="screen"))
    if value["record"]:
        nodes.append(Node(package="vibro_ros", executable="record", namespace=namespace,
                          arguments=["-o", value["record"], "--namespace", namespace or "/"],
                          output="screen"))
    return nodes + [RegisterEventHandler(OnProcessExit(
        target_action=node, on_exit=partial(_exited, ends_launch=node is nodes[0])))
        for node in nodes]


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument(
            "scenario", description="params file for the sim",
            default_value=PathJoinSubstitution([FindPackageShare("vibro_ros"), "config",
                                                "default.yaml"])),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the nodes (robot1 = /robot1)"),
        DeclareLaunchArgument("drive", default_value="false",
                              description="start the example driver (generator off in the sim)"),
        DeclareLaunchArgument("record", default_value="", description="bag directory; '' = off"),
        DeclareLaunchArgument("real_time_factor", default_value="",
                              description="sim seconds per wall second; '' = the scenario's"),
        OpaqueFunction(function=_nodes),
    ])
