# The realtime plant and the controller, each in its own container:
#   docker compose -f docker/compose.yaml up --build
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
  plant:
    <<: *ros
    command: ["ros2", "run", "manipulator_sim", "plant", "--ros-args", "-p", "mode:=realtime"]
    ipc: shareable
    # SCHED_FIFO for the plant's step thread (parameter rt_priority); without it the node warns and
    # runs with normal scheduling.
    cap_add: [SYS_NICE]
    ulimits:
      rtprio: 99

  controller:
    <<: *ros
    # controller: pid | nn_pipd | nn_pid | elnn_pid (gains: the package's config/<name>_default.yaml)
    command: ["ros2", "run", "nn_pid_controller", "controller", "--ros-args", "-p", "controller:=nn_pid"]
    network_mode: "service:plant"
    ipc: "service:plant"
    depends_on: [plant]
