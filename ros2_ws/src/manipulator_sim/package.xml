<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>manipulator_sim</name>
  <version>0.1.0</version>
  <description>Three-link planar arm model (point masses, RK4) and the 1 kHz plant node.</description>
  <maintainer email="dev@example.com">manipulator developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>manipulator_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>manipulator_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- sim.launch.py (ROS installs: launch and robot_state_publisher are not on PyPI) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-sympy</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
