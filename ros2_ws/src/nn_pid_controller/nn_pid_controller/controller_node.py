"""``ros2 run nn_pid_controller controller``: the controller node (a thin shell around the core).

Subscribes ``/joint_states``, and for every new state computes, with
:func:`nn_pid_controller.feedback.control_step` (the same function the batch engine runs),

    e = theta_r(t) - theta,  V = controller(e),  tau = sat(D(theta)(theta_r'' + V) + P + R + G)

and publishes the torque command on ``/joint_torques`` (``std_msgs/Float64MultiArray``, the
ros2_control forward-command convention, tagged in ``layout.dim[0].label`` with the stamp of the state
it answers, as the plant's lockstep mode expects), then the reference on ``/reference`` and the tracking error
on ``/tracking_error`` (types in :mod:`manipulator_sim.topics`) so a recording shows what it used.

Time: t = (stamp - first stamp) of the JointState headers, rounded to whole control periods
``h = 1 / rate_hz``. With the plant in lockstep (stamps = simulated time from 0, ``use_sim_time``)
this makes every step identical to the engine's. A state whose stamp equals the last one (a plant
re-sending its state) gets the last command again without stepping the controller; a stamp that goes
back in time (the plant was reset) restarts the controller from its initial state.

Parameters: ``controller`` ('' = the one named in the gains file), ``gains_file`` ('' = the package's
``config/<controller>_default.yaml``), ``trajectory`` ('default' or a YAML file), ``arm_params_file``
(the NOMINAL model, '' = defaults), ``torque_limit`` (200), ``rate_hz`` (1000).
"""
from __future__ import annotations

import sys

import numpy as np

from manipulator_sim import topics
from manipulator_sim.dynamics import DEFAULT_TORQUE_LIMIT, ArmParams
from manipulator_sim.trajectories import load_trajectory

from .controllers import get_spec
from .feedback import control_step
from .gains import default_gains_path, load_gains


class ControllerCore:
    """Everything the node does per message, without rclpy (also used by tests)."""

    def __init__(self, controller="", gains_file="", trajectory="default", arm_params_file="",
                 torque_limit=DEFAULT_TORQUE_LIMIT, rate_hz=1000.0):
        if controller:
            get_spec(controller)
        if not gains_file:
            if not controller:
                raise ValueError("give 'controller' or 'gains_file'")
            gains_file = str(default_gains_path(controller))
        g = load_gains(gains_file)
        if controller and g.controller != controller:
            raise ValueError(f"parameter 'controller' is '{controller}' but gains_file '{gains_file}' "
                             f"holds gains of '{g.controller}'")
        self.spec = get_spec(g.controller)
        self.gains_file = gains_file
        self.params = self.spec.pack(g.vector)
        self.derivative_start = g.derivative_start
        self.trajectory = load_trajectory(trajectory)
        self.arm_nominal = (ArmParams.from_yaml(arm_params_file) if arm_params_file else ArmParams()).as_array()
        self.torque_limit = float(torque_limit)
        if not (np.isfinite(self.torque_limit) and self.torque_limit > 0):
            raise ValueError(f"parameter 'torque_limit' must be a finite number > 0, got {torque_limit}")
        rate_hz = float(rate_hz)
        if not (np.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"parameter 'rate_hz' must be a finite number > 0, got {rate_hz}")
        self.h = 1.0 / rate_hz
        self.h_ns = int(round(1e9 / rate_hz))
        self.e, self.v, self.tau = np.zeros(3), np.zeros(3), np.zeros(3)
        self.reset()

    def reset(self):
        self.state = self.spec.init_state(self.derivative_start)
        self.t0_ns = None
        self.last_ns = None
        self.steps = 0

    def step(self, stamp_ns: int, q, qd):
        """Returns (is_new_step, t, q_ref, qd_ref, qdd_ref). The results are in self.e/v/tau."""
        if self.last_ns is not None and stamp_ns == self.last_ns:
            return False, None, None, None, None
        if self.last_ns is not None and stamp_ns < self.last_ns:
            self.reset()
        if self.t0_ns is None:
            self.t0_ns = stamp_ns
        self.last_ns = stamp_ns
        k = int(round((stamp_ns - self.t0_ns) / self.h_ns))
        t = k * self.h
        q_ref, qd_ref, qdd_ref = self.trajectory.at(t)
        control_step(self.spec.cid, self.params, self.state, np.ascontiguousarray(q, dtype=np.float64),
                     np.ascontiguousarray(qd, dtype=np.float64), q_ref, qdd_ref, self.h, self.arm_nominal,
                     self.torque_limit, self.e, self.v, self.tau)
        self.steps += 1
        return True, t, q_ref, qd_ref, qdd_ref


def main(args=None):
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from manipulator_sim.plant_node import make_command

    class ControllerNode(Node):
        def __init__(self):
            super().__init__("nn_pid_controller")
            self.declare_parameter("controller", "")
            self.declare_parameter("gains_file", "")
            self.declare_parameter("trajectory", "default")
            self.declare_parameter("arm_params_file", "")
            self.declare_parameter("torque_limit", DEFAULT_TORQUE_LIMIT)
            self.declare_parameter("rate_hz", 1000.0)
            gp = lambda n: self.get_parameter(n).value  # noqa: E731
            self.core = ControllerCore(gp("controller"), gp("gains_file"), gp("trajectory"),
                                       gp("arm_params_file"), gp("torque_limit"), gp("rate_hz"))
            # states: only the newest matters (realtime: never work through a backlog; lockstep: the plant
            # waits for each answer anyway); outputs: deep enough that a recorder misses nothing
            state_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
            # relative names: /joint_states etc. in the root namespace, remappable and namespaceable
            rel = lambda name: name.lstrip("/")  # noqa: E731
            self.pub_tau = self.create_publisher(Float64MultiArray, rel(topics.JOINT_TORQUES), qos)
            self.pub_ref = self.create_publisher(JointState, rel(topics.REFERENCE), qos)
            self.pub_err = self.create_publisher(JointState, rel(topics.TRACKING_ERROR), qos)
            self.sub = self.create_subscription(JointState, rel(topics.JOINT_STATES), self.on_state, state_qos)
            self.bad = 0
            self.get_logger().info(f"controller '{self.core.spec.name}' ({self.core.spec.dim} parameters) "
                                   f"from {self.core.gains_file}")

        def _order(self, msg):
            if len(msg.position) != 3 or len(msg.velocity) != 3:
                return None
            if msg.name and list(msg.name) != list(topics.JOINT_NAMES):
                try:
                    idx = [list(msg.name).index(n) for n in topics.JOINT_NAMES]
                except ValueError:
                    return None
                return np.array(msg.position)[idx], np.array(msg.velocity)[idx]
            return np.array(msg.position), np.array(msg.velocity)

        def on_state(self, msg):
            qq = self._order(msg)
            if qq is None or not (np.all(np.isfinite(qq[0])) and np.all(np.isfinite(qq[1]))):
                self.bad += 1
                self.get_logger().warning(f"ignored a malformed joint state ({self.bad} so far)",
                                          throttle_duration_sec=1.0)
                return
            stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            new, t, q_ref, qd_ref, qdd_ref = self.core.step(stamp_ns, *qq)
            # tagged with the stamp it answers (the plant's lockstep convention), so a repeated
            # answer can never be taken for the next step
            self.pub_tau.publish(make_command(self.core.tau, msg.header.stamp))
            if not new:
                return
            ref = JointState()
            ref.header.stamp = msg.header.stamp
            ref.name = list(topics.JOINT_NAMES)
            ref.position, ref.velocity, ref.effort = q_ref.tolist(), qd_ref.tolist(), qdd_ref.tolist()
            self.pub_ref.publish(ref)
            err = JointState()
            err.header.stamp = msg.header.stamp
            err.name = list(topics.JOINT_NAMES)
            err.position, err.velocity, err.effort = (self.core.e.tolist(), self.core.v.tolist(),
                                                      self.core.tau.tolist())
            self.pub_err.publish(err)

    rclpy.init(args=args)
    try:
        node = ControllerNode()
    except (ValueError, rclpy.exceptions.ParameterException) as exc:
        print(f"controller: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    # the EventsExecutor driven by a spin_once loop keeps up with 1 kHz (the default executor does not;
    # see ../shared/notes/ros2-jazzy-from-pypi.md)
    try:
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
    except ImportError:  # pragma: no cover - older rclpy
        from rclpy.executors import SingleThreadedExecutor

        executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
