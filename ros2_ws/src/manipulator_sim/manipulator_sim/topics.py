"""Topic names and types, and the joint names: the one place every node, recorder and report uses.

Headless recordings (``evaluate -p record:=...``, the end of ``tune``) write the same topics,
with the same types, as a live run through the ROS graph, so one set of Foxglove / PlotJuggler
layouts fits both. Each name below says who publishes it and what it carries (the README's
topic table lists them too).
"""

#: The arm's joints, in the order of every array (state, command, gains).
JOINT_NAMES = ("joint1", "joint2", "joint3")

#: plant: position, velocity, effort = the torque that acted on the joint (command after saturation
#: + disturbance); stamp = t_k.
JOINT_STATES = "/joint_states"
#: controller -> plant: the torque command (3 values; ros2_control's forward-command convention).
JOINT_TORQUES = "/joint_torques"
#: controller -> plant: the same command, header.stamp = stamp of the joint state it answers,
#: effort = the 3 torques (lockstep pairing, see manipulator_sim.lockstep).
JOINT_TORQUES_STAMPED = "/joint_torques_stamped"
#: controller: reference position, velocity; effort = reference acceleration.
REFERENCE = "/reference"
#: controller: position = e = theta_r - theta, velocity = V (outer-loop output), effort = the
#: torque command sent for it.
TRACKING_ERROR = "/tracking_error"
#: plant (lockstep) / replay: simulated time.
CLOCK = "/clock"
#: plant: loop statistics (1 Hz).
PLANT_TIMING = "/plant/timing"
#: plant: step-loop status (1 Hz).
DIAGNOSTICS = "/diagnostics"
#: plant / replay: the arm for 3D views.
ARM_MARKERS = "/arm_markers"
#: plant: the arm's URDF (transient local).
ROBOT_DESCRIPTION = "/robot_description"
#: tune: one message per iteration.
TUNING_PROGRESS = "/tuning/progress"
#: tuning recordings: the run's config.yaml.
TUNING_CONFIG = "/tuning/config"
#: headless recordings: an episode's metrics, once at its last step (docs/recording.md).
EPISODE_METRICS = "/episode_metrics"

TYPES = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    JOINT_TORQUES: "std_msgs/msg/Float64MultiArray",
    JOINT_TORQUES_STAMPED: "sensor_msgs/msg/JointState",
    REFERENCE: "sensor_msgs/msg/JointState",
    TRACKING_ERROR: "sensor_msgs/msg/JointState",
    CLOCK: "rosgraph_msgs/msg/Clock",
    PLANT_TIMING: "manipulator_interfaces/msg/PlantTiming",
    DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
    ARM_MARKERS: "visualization_msgs/msg/MarkerArray",
    ROBOT_DESCRIPTION: "std_msgs/msg/String",
    TUNING_PROGRESS: "manipulator_interfaces/msg/TuningProgress",
    TUNING_CONFIG: "std_msgs/msg/String",
    EPISODE_METRICS: "manipulator_interfaces/msg/EpisodeMetrics",
}

#: The topics of one closed-loop episode (plant + controller), as a live run publishes them and as
#: a headless recording writes them (under a per-episode prefix there).
EPISODE_TOPICS = (JOINT_STATES, JOINT_TORQUES, JOINT_TORQUES_STAMPED, REFERENCE, TRACKING_ERROR)


def relative(topic: str) -> str:
    """The name without its leading slash, for publishers and subscriptions that follow the node's
    namespace and remappings (``/joint_states`` -> ``joint_states``).
    """
    return topic.lstrip("/")
