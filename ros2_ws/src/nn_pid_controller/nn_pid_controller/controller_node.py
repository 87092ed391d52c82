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

from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from manipulator_common.runtime import guarded, run_node
from manipulator_sim import topics
from manipulator_sim.lockstep import plain_command, stamped_command

from .core import CONTROLLER_PARAMETERS, ControllerCore, gains_table, order_joint_state
from .gains import GAINS_PREFIX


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


def main(args=None) -> int:
    # rclpy's EventsExecutor driven by spin_once keeps up with 1 kHz (the default executor does not)
    return run_node(ControllerNode, prog="controller", args=args)


if __name__ == "__main__":
    sys.exit(main())
