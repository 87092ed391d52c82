# The simulated arm, a controller, robot_state_publisher and the Foxglove bridge, from the launch file:
#   docker compose -f docker/compose.yaml up --build
# then open ws://localhost:8765 in the Foxglove app or Lichtblick >= 1.22.1 (the bridge,
# manipulator_foxglove's foxglove_bridge, speaks foxglove.sdk.v1) and import
# docs/foxglove/layout.json.
# Inside the container the bridge listens on every interface of the container's own network namespace
# (bridge_host:=0.0.0.0); the host publishes the port on its loopback interface only.
#
# The plant and the controller in separate containers instead (no bridge):
#   docker compose -f docker/compose.yaml --profile split up --build plant controller
# The controller shares the plant's network and IPC namespaces, so DDS discovery stays on loopback
# (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) and Fast DDS can use shared memory between them.
name: nn-pid-manipulator

x-ros: &ros
  image: nn-pid-manipulator:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
  init: true
  stop_signal: SIGINT
  stop_grace_period: 5s

services:
  sim:
    <<: *ros
    # launch arguments: mode (realtime | lockstep), controller (pid | nn_pipd | nn_pid | elnn_pid),
    # gains_file, arm_params_file, bridge, bridge_host, bridge_port, robot_state_publisher
    command: ["ros2", "launch", "manipulator_sim", "sim.launch.py", "controller:=nn_pid",
              "bridge_host:=0.0.0.0", "bridge_port:=8765"]
    ports:
      - "127.0.0.1:8765:8765"
    # SCHED_FIFO for the plant's step thread (parameter rt_priority); without it the node warns and
    # runs with normal scheduling.
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99

  plant:
    <<: *ros
    profiles: [split]
    command: ["ros2", "run", "manipulator_sim", "plant", "--ros-args", "-p", "mode:=realtime"]
    ipc: shareable
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99

  controller:
    <<: *ros
    profiles: [split]
    # controller: pid | nn_pipd | nn_pid | elnn_pid (gains: the package's config/<name>_default.yaml)
    command: ["ros2", "run", "nn_pid_controller", "controller", "--ros-args", "-p", "controller:=nn_pid"]
    network_mode: "service:plant"
    ipc: "service:plant"
    depends_on: [plant]
