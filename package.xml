<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>vibro_ros</name>
  <version>0.1.0</version>
  <description>
    Simulator of a vibration-driven robot's suspension (hinged spring-damper legs, dry friction,
    stick/slip/flight contact) that runs as a virtual ROS 2 device: it subscribes a wrench
    command and publishes odometry, contact forces, the contact mode, markers, diagnostics and
    /clock, like the robot's hardware driver would.
  </description>
  <maintainer email="maintainers@vibro-ros.invalid">vibro_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- ROS client library and message packages (from ros-jazzy-* wheels, or a system ROS 2 Jazzy) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- /tf. Not among the PyPI wheels: scripts/bootstrap.sh builds it there (interfaces/tf2_msgs). -->
  <exec_depend>tf2_msgs</exec_depend>

  <!-- Python libraries -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- MCAP writer/reader for the recorder. It is a pip-only rosdep key: where your rosdep
       sources lack it, install from requirements.txt (pip install mcap mcap-ros2-support)
       and call rosdep with skip-keys "python3-mcap-pip python3-mcap-ros2-support-pip". -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-mcap-ros2-support-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-colcon-common-extensions</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
