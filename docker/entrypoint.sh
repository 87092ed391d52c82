#!/bin/bash
# The image's entry point: the workspace's own environment (the venv with requirements.lock, the
# colcon install: what CI tests) for every command, and the apt ROS 2 command line beside it.
set -e
source /ws/tools/env.sh
# the workspace nodes' environment, for ros2 launch (sim.launch.py passes it to them)
export MANIPULATOR_NODE_ENV=/tmp/manipulator_node_env
env -0 > "$MANIPULATOR_NODE_ENV"
# tools/bin/ros2 runs `ros2 run` itself and hands every other verb (launch, topic, param, bag, ...)
# to the apt installation's ros2 with its own environment
export ROS2_CLI_SETUP=/opt/ros/jazzy/setup.bash
exec "$@"
