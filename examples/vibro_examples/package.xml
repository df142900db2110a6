<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vibro_examples</name>
  <version>0.1.0</version>
  <description>
    Example user nodes for the vibro_ros virtual robot (a bang-bang speed controller) and
    their pytest suite, written against the public test harness vibro_ros.testing only.
  </description>
  <maintainer email="maintainers@vibro-ros.invalid">vibro_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>

  <test_depend>vibro_ros</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
