<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>manipulator_foxglove</name>
  <version>0.1.0</version>
  <description>The live view: a ROS 2 to Foxglove WebSocket bridge on foxglove-sdk (the foxglove_bridge executable).</description>
  <maintainer email="dev@example.com">manipulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>manipulator_common</exec_depend>
  <!-- topic names and types (manipulator_sim.topics) -->
  <exec_depend>manipulator_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <!-- the types of the topics bridged by default (imported by name, manipulator_sim.topics.TYPES) -->
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>manipulator_interfaces</exec_depend>
  <!-- foxglove-sdk (PyPI only, no rosdep key; docker/Dockerfile installs it with pip, pinned: its
       WebSocket protocol changed in 0.30) -->
  <!-- pip: foxglove-sdk -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>ament_index_python</test_depend>
  <test_depend>manipulator_recording</test_depend>
  <test_depend>nn_pid_controller</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
