"""``ros2 run nn_pid_controller controller``: the controller node (a thin shell around the core).

Subscribes ``joint_states``, and for every new state computes, with
:func:`nn_pid_controller.feedback.control_step` (the same function the batch engine runs),

    e = theta_r(t) - theta,  V = controller(e),  tau = sat(D(theta)(theta_r'' + V) + P + R + G)

and publishes the command twice, as the plant and ros2_control tools expect it: on ``joint_torques``
(``std_msgs/Float64MultiArray``, the forward-command convention) and on ``joint_torques_stamped``
(``sensor_msgs/JointState`` stamped with the state it answers: the lockstep pairing,
:mod:`manipulator_sim.lockstep`); then the reference on ``reference`` and the tracking error on
``tracking_error`` (types in :mod:`manipulator_sim.topics`), so a recording shows what it used.

Time: t = (stamp - first stamp) of the joint states, rounded to whole control periods h = 1 / rate_hz.
With the plant in lockstep (stamps = simulated time from 0, ``use_sim_time``) every step is the
engine's. A state whose stamp equals the last one (a plant re-sending it) gets the last command again
without stepping the controller; a stamp that goes back (a reset) restarts the controller.

Missed states (a realtime plant whose states this node could not all answer on a loaded machine): the
step uses the true sample interval, dt = (k - k_last) h, capped at :data:`MAX_GAP_STEPS` periods
(a longer gap: the plant paused or stopped), for the integral and the differences; with dt = h
regardless, a derivative over two periods would read as twice the rate and the loop's derivative gain
would double, which made a realtime soak diverge after 94 s. In lockstep every step is a new k (dt = h),
so the engine's numbers are unchanged.

Parameters (:data:`CONTROLLER_PARAMETERS`, plus one ``gains.<joint>.<name>`` per gain of the selected
controller, as ros2_controllers name them): the gains come from ``gains_file`` (default: the package's
example of ``controller``) and are overridden by ``--params-file best_gains.yaml`` or ``-p``; they may
be changed while running (``ros2 param set /nn_pid_controller gains.joint1.p 500.0``) and take effect at
the next step; ``torque_limit`` too. Everything else is read-only.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from manipulator_sim import topics
from manipulator_sim.dynamics import DEFAULT_TORQUE_LIMIT, ArmParams
from manipulator_sim.parameters import ConfigError, Param, ParameterTable
from manipulator_sim.trajectories import load_trajectory

from .controllers import CONTROLLERS, DERIVATIVE_START, get_spec
from .feedback import control_step
from .gains import GAINS_PREFIX, default_gains_path, gains_parameter_names, load_gains


def _trajectory_ok(spec: str) -> None:
    load_trajectory(spec)


def _arm_ok(path: str) -> None:
    if path:
        ArmParams.from_yaml(path)


CONTROLLER_PARAMETERS = ParameterTable([
    Param("controller", "string", "", "the controller: " + ", ".join(CONTROLLERS) + " ('' = the one "
          "named in gains_file)", choices=("",) + tuple(CONTROLLERS)),
    Param("gains_file", "string", "", "gains file (a ROS parameters file; '' = the package's "
          "config/<controller>_default.yaml); gains.* parameters override it"),
    Param("derivative_start", "string", "", "error history before the first step: first_error (no "
          "derivative kick) or zero (the paper's zero initial conditions); '' = the gains file's, else "
          "first_error", choices=("",) + DERIVATIVE_START),
    Param("trajectory", "string", "default", "reference: a name (default, paper, smooth) or a YAML file",
          check=_trajectory_ok),
    Param("arm_params_file", "string", "", "the controller's NOMINAL model (feedback linearization); "
          "'' = the defaults", check=_arm_ok),
    Param("torque_limit", "double", DEFAULT_TORQUE_LIMIT, "commands are saturated at +/- this (N m)",
          read_only=False, range=(0.0, float("inf")), exclusive_low=True),
    Param("rate_hz", "double", 1000.0, "control rate (Hz): h = 1 / rate_hz", range=(0.0, 100000.0),
          exclusive_low=True),
    Param("state_timeout_s", "double", 1.0, "warn once when no joint state came for this long (the plant "
          "stopped or went away); the controller keeps waiting", range=(0.0, float("inf")), exclusive_low=True),
])


def gains_table(spec, vector) -> ParameterTable:
    """The ``gains.<joint>.<name>`` parameters of ``spec``, defaults from ``vector``, changeable."""
    return ParameterTable(
        Param(name, "double", float(v), f"{spec.name} ({spec.equations}): gain '{name.rsplit('.', 1)[1]}' of "
              f"{name.split('.')[1]}", read_only=False)
        for name, v in zip(gains_parameter_names(spec), vector))


#: Longest gap between two answered states taken as the sample interval (periods); beyond it the
#: plant paused or stopped, and the step uses this many periods.
MAX_GAP_STEPS = 100


class ControllerCore:
    """Everything the node does per message, without rclpy (also used by tests)."""

    def __init__(self, controller="", gains_file="", trajectory="default", arm_params_file="",
                 torque_limit=DEFAULT_TORQUE_LIMIT, rate_hz=1000.0, derivative_start=""):
        if controller:
            get_spec(controller)
        if not gains_file:
            if not controller:
                raise ConfigError("controller", "give 'controller' or 'gains_file'")
            gains_file = str(default_gains_path(controller))
        try:
            g = load_gains(gains_file)
        except ValueError as exc:
            raise ConfigError("gains_file", str(exc)) from None
        if controller and g.controller != controller:
            raise ConfigError("controller", f"is '{controller}' but gains_file '{gains_file}' holds gains of "
                                            f"'{g.controller}'")
        self.spec = get_spec(g.controller)
        self.gains_file = gains_file
        self.vector = g.vector.copy()
        self.params = self.spec.pack(self.vector)
        self.derivative_start = derivative_start or g.derivative_start
        self.trajectory = load_trajectory(trajectory)
        self.arm_nominal = (ArmParams.from_yaml(arm_params_file) if arm_params_file else ArmParams()).as_array()
        self.torque_limit = float(torque_limit)
        self.h = 1.0 / float(rate_hz)
        self.h_ns = int(round(1e9 / float(rate_hz)))
        self.e, self.v, self.tau = np.zeros(3), np.zeros(3), np.zeros(3)
        # compile / load the step now, not in the first message's callback
        control_step(self.spec.cid, self.params, self.spec.init_state(self.derivative_start), np.zeros(3),
                     np.zeros(3), np.zeros(3), np.zeros(3), self.h, self.arm_nominal, self.torque_limit,
                     self.e, self.v, self.tau)
        self.reset()

    def set_gains(self, changes: dict) -> None:
        """Apply ``{"gains.joint1.kp1": value, ...}`` from the next step on."""
        names = gains_parameter_names(self.spec)
        for name, value in changes.items():
            self.vector[names.index(name)] = float(value)
        self.params[:, : self.spec.n_params] = self.vector.reshape(3, self.spec.n_params)

    def reset(self):
        self.state = self.spec.init_state(self.derivative_start)
        self.t0_ns = None
        self.last_ns = None
        self.last_k = None
        self.steps = 0
        self.missed = 0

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
        n = 1 if self.last_k is None else min(max(k - self.last_k, 1), MAX_GAP_STEPS)
        self.missed += n - 1
        self.last_k = k
        q_ref, qd_ref, qdd_ref = self.trajectory.at(t)
        control_step(self.spec.cid, self.params, self.state, np.ascontiguousarray(q, dtype=np.float64),
                     np.ascontiguousarray(qd, dtype=np.float64), q_ref, qdd_ref, n * self.h, self.arm_nominal,
                     self.torque_limit, self.e, self.v, self.tau)
        self.steps += 1
        return True, t, q_ref, qd_ref, qdd_ref


def order_joint_state(msg):
    """(position, velocity) of a JointState in joint1..joint3 order, or None if it is malformed."""
    if len(msg.position) != 3 or len(msg.velocity) != 3:
        return None
    if msg.name and list(msg.name) != list(topics.JOINT_NAMES):
        try:
            idx = [list(msg.name).index(n) for n in topics.JOINT_NAMES]
        except ValueError:
            return None
        q, qd = np.array(msg.position)[idx], np.array(msg.velocity)[idx]
    else:
        q, qd = np.array(msg.position), np.array(msg.velocity)
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        return None
    return q, qd


import rclpy  # noqa: E402  (the core above imports without rclpy)
from rclpy.executors import ExternalShutdownException  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from manipulator_sim.callbacks import guarded, init  # noqa: E402
from manipulator_sim.lockstep import plain_command, stamped_command  # noqa: E402


class ControllerNode(Node):
    """The controller node; raises :class:`ConfigError` for invalid parameters."""

    def __init__(self, **kwargs):
        super().__init__("nn_pid_controller", **kwargs)
        p = CONTROLLER_PARAMETERS.declare(self, on_change=self._on_parameters,
                                          scope=lambda n: not n.startswith(GAINS_PREFIX + "."))
        self.core = ControllerCore(p["controller"], p["gains_file"], p["trajectory"], p["arm_params_file"],
                                   p["torque_limit"], p["rate_hz"], p["derivative_start"])
        gains = gains_table(self.core.spec, self.core.vector)
        values = gains.declare(self, on_change=self._on_gains, unknown="error",
                               scope=lambda n: n.startswith(GAINS_PREFIX + "."))
        self.core.set_gains(values)  # --params-file / -p overrides of the gains file
        # states: only the newest matters (realtime: never work through a backlog; lockstep: the plant
        # waits for each answer anyway); outputs: deep enough that a recorder misses nothing
        state_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        rel = topics.relative
        self.pub_tau = self.create_publisher(Float64MultiArray, rel(topics.JOINT_TORQUES), qos)
        self.pub_stamped = self.create_publisher(JointState, rel(topics.JOINT_TORQUES_STAMPED), qos)
        self.pub_ref = self.create_publisher(JointState, rel(topics.REFERENCE), qos)
        self.pub_err = self.create_publisher(JointState, rel(topics.TRACKING_ERROR), qos)
        self.sub = self.create_subscription(JointState, rel(topics.JOINT_STATES), guarded(self, self._answer),
                                            state_qos)
        self._plain, self._stamped = Float64MultiArray(), None
        self.bad = 0
        self._state_timeout = p["state_timeout_s"]
        self._last_state = None
        self._silent = False
        # wall time: with use_sim_time a ROS timer would stop with /clock, i.e. with the plant
        from rclpy.clock import Clock, ClockType

        self._watch = self.create_timer(min(self._state_timeout / 4, 0.25), guarded(self, self._state_watchdog),
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        c = self.core
        self.get_logger().info(f"controller '{c.spec.name}' ({c.spec.dim} parameters) from {c.gains_file}, "
                               f"derivative_start {c.derivative_start}, trajectory {c.trajectory.name}")

    def _on_parameters(self, changes: dict):
        if "torque_limit" in changes:
            self.core.torque_limit = float(changes["torque_limit"])
        self.get_logger().info("changed " + ", ".join(f"{k} = {v}" for k, v in changes.items())
                               + " (from the next step)")

    def _on_gains(self, changes: dict):
        self.core.set_gains(changes)
        self.get_logger().info(f"changed {len(changes)} gain(s) from the next step: "
                               + ", ".join(f"{k} = {v:g}" for k, v in list(changes.items())[:6])
                               + (" ..." if len(changes) > 6 else ""))

    def _state_watchdog(self):
        if self._last_state is None or self._silent:
            return
        quiet = time.monotonic() - self._last_state
        if quiet >= self._state_timeout:
            self._silent = True
            self.get_logger().warning(f"no joint state for {quiet:.1f} s (the plant stopped or went away): "
                                      f"waiting; a plant that starts again restarts the controller")

    def _answer(self, msg):
        now = time.monotonic()
        if self._silent:
            self._silent = False
            self.get_logger().info(f"joint states again after {now - self._last_state:.1f} s")
        self._last_state = now
        qq = order_joint_state(msg)
        if qq is None:
            self.bad += 1
            self.get_logger().warning(f"ignored a malformed joint state ({self.bad} so far)",
                                      throttle_duration_sec=1.0)
            return
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        new, t, q_ref, qd_ref, qdd_ref = self.core.step(stamp_ns, *qq)
        tau = self.core.tau
        self._stamped = stamped_command(tau, msg.header.stamp, self._stamped)
        self.pub_stamped.publish(self._stamped)
        self.pub_tau.publish(plain_command(tau, self._plain))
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
        err.position, err.velocity, err.effort = self.core.e.tolist(), self.core.v.tolist(), tau.tolist()
        self.pub_err.publish(err)


def main(args=None):
    stop = init(args)   # SIGINT/SIGTERM set a flag: the loop below ends between callbacks
    # the EventsExecutor driven by a spin_once loop keeps up with 1 kHz (the default executor does not;
    # see ../shared/notes/ros2-jazzy-from-pypi.md)
    from rclpy.experimental import EventsExecutor

    node = None
    rc = 0
    try:
        node = ControllerNode()
        executor = EventsExecutor()
        executor.add_node(node)
        while rclpy.ok() and not node.interrupted and not stop:
            executor.spin_once(timeout_sec=0.1)
    except ConfigError as exc:
        print(f"controller: {exc}", file=sys.stderr)
        rc = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop.ignore()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":
    sys.exit(main())
