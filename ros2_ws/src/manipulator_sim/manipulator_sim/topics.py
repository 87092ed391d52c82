"""Topic names and types shared by the plant, the controller node, the recorders and the report.

Headless recordings (``evaluate -p record:=...``, the end of ``tune``) write the same topics, with the
same types, as a live run through the ROS graph, so one set of Foxglove / PlotJuggler layouts fits both.

========================  ===============================  ==========================================
topic                     type                             content
========================  ===============================  ==========================================
/joint_states             sensor_msgs/msg/JointState       plant: position, velocity, effort = torque
                                                           that acted on the joint (command after
                                                           saturation + disturbance); stamp = t_k
/joint_torques            std_msgs/msg/Float64MultiArray   controller: the torque command (3 values)
/reference                sensor_msgs/msg/JointState       controller: reference position, velocity;
                                                           effort = reference acceleration
/tracking_error           sensor_msgs/msg/JointState       controller: position = e = theta_r - theta,
                                                           velocity = V (outer-loop output),
                                                           effort = the torque command sent for it
/clock                    rosgraph_msgs/msg/Clock          plant (lockstep) / replay: simulated time
/plant/timing             manipulator_interfaces/msg/PlantTiming
/arm_markers              visualization_msgs/msg/MarkerArray
/tuning/progress          manipulator_interfaces/msg/TuningProgress
========================  ===============================  ==========================================
"""

JOINT_NAMES = ("joint1", "joint2", "joint3")

JOINT_STATES = "/joint_states"
JOINT_TORQUES = "/joint_torques"
REFERENCE = "/reference"
TRACKING_ERROR = "/tracking_error"
CLOCK = "/clock"
PLANT_TIMING = "/plant/timing"
ARM_MARKERS = "/arm_markers"
TUNING_PROGRESS = "/tuning/progress"

TYPES = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    JOINT_TORQUES: "std_msgs/msg/Float64MultiArray",
    REFERENCE: "sensor_msgs/msg/JointState",
    TRACKING_ERROR: "sensor_msgs/msg/JointState",
    CLOCK: "rosgraph_msgs/msg/Clock",
    PLANT_TIMING: "manipulator_interfaces/msg/PlantTiming",
    ARM_MARKERS: "visualization_msgs/msg/MarkerArray",
    TUNING_PROGRESS: "manipulator_interfaces/msg/TuningProgress",
}
