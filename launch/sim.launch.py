"""Launch the vibro_ros sim, optionally with the example driver and the recorder (full ROS 2
installs: ``ros2 launch vibro_ros sim.launch.py``).

Arguments::

    scenario:=PATH      params file for the sim (default: the installed config/default.yaml)
    namespace:=NS       namespace of every node (default: none); frames get it as prefix
    drive:=true         also start the example driver on sim time; the sim's built-in
                        generator is then switched off, so the driver alone walks the robot
    record:=DIR         also record the sim's topics from the graph into the bag DIR
    real_time_factor:=F sim seconds per wall second (default: the scenario's)

    ros2 launch vibro_ros sim.launch.py namespace:=robot1 drive:=true record:=runs/run1
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

NO_GENERATOR = {"excitation.x.amplitude": 0.0, "excitation.y.amplitude": 0.0}


def _nodes(context):
    """The nodes for the arguments' values (read once, at launch)."""
    value = {name: LaunchConfiguration(name).perform(context)
             for name in ("scenario", "namespace", "drive", "record", "real_time_factor")}
    drive = value["drive"].lower() in ("true", "1", "yes")
    overrides = dict(NO_GENERATOR) if drive else {}
    if value["real_time_factor"]:
        overrides["real_time_factor"] = float(value["real_time_factor"])
    namespace = value["namespace"]
    nodes = [Node(package="vibro_ros", executable="sim", name="vibro_sim", namespace=namespace,
                  parameters=[value["scenario"], overrides], output="screen")]
    if drive:
        nodes.append(Node(package="vibro_ros", executable="drive", namespace=namespace,
                          parameters=[{"use_sim_time": True}], output="screen"))
    if value["record"]:
        nodes.append(Node(package="vibro_ros", executable="record", namespace=namespace,
                          arguments=["-o", value["record"], "--namespace", namespace or "/"],
                          output="screen"))
    return nodes


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        DeclareLaunchArgument(
            "scenario", description="params file for the sim",
            default_value=PathJoinSubstitution([FindPackageShare("vibro_ros"), "config",
                                                "default.yaml"])),
        DeclareLaunchArgument("namespace", default_value="", description="namespace of the nodes"),
        DeclareLaunchArgument("drive", default_value="false",
                              description="start the example driver (generator off in the sim)"),
        DeclareLaunchArgument("record", default_value="", description="bag directory; '' = off"),
        DeclareLaunchArgument("real_time_factor", default_value="",
                              description="sim seconds per wall second; '' = the scenario's"),
        OpaqueFunction(function=_nodes),
    ])
