<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <!-- The one message of ROS 2 Jazzy's tf2_msgs that vibro_ros needs (/tf), for installs without
       it (the PyPI wheels have none). scripts/bootstrap.sh builds it into the venv; where a
       tf2_msgs is installed already it builds nothing. COLCON_IGNORE keeps a workspace's
       `colcon build` from building it next to the system's. -->
  <name>tf2_msgs</name>
  <version>0.36.19</version>
  <description>tf2_msgs/TFMessage (the definition of ROS 2 Jazzy's tf2_msgs, same type hash)</description>
  <maintainer email="maintainers@vibro-ros.invalid">vibro_ros maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
