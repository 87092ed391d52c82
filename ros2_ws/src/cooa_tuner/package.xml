<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cooa_tuner</name>
  <version>0.1.0</version>
  <description>Coot optimization algorithm, the objective, the batch episode engine, the episode server, tune and evaluate.</description>
  <maintainer email="dev@example.com">manipulator developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>manipulator_common</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>manipulator_interfaces</exec_depend>
  <exec_depend>manipulator_sim</exec_depend>
  <exec_depend>nn_pid_controller</exec_depend>
  <exec_depend>manipulator_recording</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pip: cma -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-psutil</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
