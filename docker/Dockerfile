# The workspace on the official ROS 2 Jazzy image (Ubuntu 24.04, apt ROS, the full ros2 CLI).
# Build from the repository root (the build context is the repository):
#   docker compose -f docker/compose.yaml build
#   docker build -f docker/Dockerfile -t nn-pid-manipulator:jazzy .
FROM ros:jazzy

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_BREAK_SYSTEM_PACKAGES=1 \
    PIP_NO_CACHE_DIR=1 \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
    NUMBA_CACHE_DIR=/ws/.numba-cache

WORKDIR /ws
COPY ros2_ws/src /ws/src

# Every dependency the package.xml files declare, by its rosdep key (apt packages on Ubuntu 24.04:
# numpy, scipy, numba, PyYAML, matplotlib, the message packages, robot_state_publisher, launch ...).
RUN source /opt/ros/jazzy/setup.bash \
    && apt-get update \
    && apt-get install -y --no-install-recommends python3-pip \
    && rosdep update --rosdistro jazzy \
    && rosdep install --from-paths src --ignore-src -y --rosdistro jazzy \
    && rm -rf /var/lib/apt/lists/*

# The dependencies that have no rosdep key (each package.xml names them in a "pip:" comment): the
# MCAP library and its compressors (mcap, zstandard, lz4), the optimizer comparison (cma), the live
# view (foxglove-sdk, its WebSocket protocol changed in 0.30: pinned).
RUN pip3 install mcap zstandard lz4 cma foxglove-sdk==0.30.3

RUN source /opt/ros/jazzy/setup.bash \
    && colcon build --event-handlers console_direct- --cmake-args -DBUILD_TESTING=OFF

# Compile the plant's numba kernels once into the image's cache (fast first start).
RUN source /ws/install/setup.bash \
    && python3 -c "import numpy as np; from manipulator_sim import dynamics as d; \
x = np.array([0., -0.7, -1., 0., 0., 0.]); o = np.empty(6); t = np.empty(3); \
d.plant_step(x, np.zeros(3), 0.0, 1e-3, d.ArmParams().as_array(), 200.0, d.NO_DISTURBANCE, 100.0, o, t); \
d.forward_kinematics_into(x[:3], d.ArmParams().as_array(), np.empty((3, 2)))"

# Entry point: both setups sourced, then the command (exec: signals reach the node).
RUN printf '%s\n' '#!/bin/bash' 'set -e' 'source /opt/ros/jazzy/setup.bash' \
        'source /ws/install/setup.bash' 'exec "$@"' > /entrypoint.sh \
    && chmod +x /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "launch", "manipulator_sim", "sim.launch.py"]
