<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>manipulator_recording</name>
  <version>0.1.0</version>
  <description>ROS 2 MCAP recordings in the rosbag2 conventions: message definitions, CDR encoders, a SIGKILL-safe writer, a reader tolerant of truncated and corrupt files, headless episode recording, and the record and replay executables.</description>
  <maintainer email="dev@example.com">manipulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>manipulator_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>manipulator_interfaces</exec_depend>
  <exec_depend>manipulator_sim</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- mcap-ros2-support has a rosdep key (ros/rosdistro rosdep/python.yaml, a pip installer); the
       MCAP library and its compressors have none (docker/Dockerfile installs them with pip, one per line below) -->
  <exec_depend>mcap-ros2-support</exec_depend>
  <!-- pip: mcap -->
  <!-- pip: zstandard -->
  <!-- pip: lz4 -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
