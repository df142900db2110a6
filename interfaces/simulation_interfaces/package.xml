<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- The interfaces of ROS 2's standard simulation_interfaces (Jazzy, 1.5.1) that the vibro_ros
       sim and fleet serve, for installs without the package (the PyPI wheels have none): the
       same names, fields and constants, so the same type hashes (test/ros/test_interface_hashes.py
       compares them with the real package's), with comments of our own. scripts/bootstrap.sh
       builds it into $VENV/opt/vibro_simulation_interfaces; where a simulation_interfaces is
       installed already it builds nothing. COLCON_IGNORE keeps a workspace's `colcon build`
       from building it next to the system's. -->
  <name>simulation_interfaces</name>
  <version>1.5.1</version>
  <description>Part of simulation_interfaces (ROS 2 Jazzy): what the vibro_ros sim serves</description>
  <maintainer email="maintainers@vibro-ros.invalid">vibro_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>action_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
