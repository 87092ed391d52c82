"""``ros2 run nn_pid_controller controller``: the controller node (a thin shell around the core).

For every new joint state it runs :class:`~nn_pid_controller.core.ControllerCore` (the function
the batch engine runs) and publishes the command: ``joint_torques_stamped`` (stamped with the state
it answers: the plant's pairing) and, when someone subscribes, ``joint_torques`` (the ros2_control
forward-command convention), ``reference`` and ``tracking_error``. States and commands travel as
CDR bytes (:mod:`manipulator_common.cdr`). Parameters, time and gains: ``docs/controllers.md``.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from manipulator_common.runtime import guarded, run_node
from manipulator_sim import topics
from manipulator_sim.lockstep import PLAIN_COMMAND_WIRE, STAMPED_COMMAND_WIRE, STATE_WIRE
from manipulator_sim.realtime import fifo_all_threads

from .core import CONTROLLER_PARAMETERS, ControllerCore, gains_table, order_joint_state
from .gains import GAINS_PREFIX


class ControllerNode(Node):
    """The controller node; raises :class:`~manipulator_common.parameters.ConfigError` for invalid
    parameters.
    """

    def __init__(self, **kwargs):
        super().__init__("nn_pid_controller", **kwargs)
        p = CONTROLLER_PARAMETERS.declare(self, on_change=self._on_parameters,
                                          scope=lambda n: not n.startswith(GAINS_PREFIX + "."))
        self.core = ControllerCore(p["controller"], p["gains_file"], p["trajectory"],
                                   p["arm_params_file"], p["torque_limit"], p["rate_hz"],
                                   p["derivative_start"])
        gains = gains_table(self.core.spec, self.core.vector)
        values = gains.declare(self, on_change=self._on_gains, unknown="error",
                               scope=lambda n: n.startswith(GAINS_PREFIX + "."))
        self.core.set_gains(values)  # --params-file / -p overrides of the gains file
        # states: only the newest matters (realtime: never work through a backlog; lockstep: the
        # plant waits for each answer anyway); outputs: deep enough that a recorder misses nothing
        state_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        rel = topics.relative
        self.pub_stamped = self.create_publisher(JointState, rel(topics.JOINT_TORQUES_STAMPED), qos)
        self.pub_tau = self.create_publisher(Float64MultiArray, rel(topics.JOINT_TORQUES), qos)
        self.pub_ref = self.create_publisher(JointState, rel(topics.REFERENCE), qos)
        self.pub_err = self.create_publisher(JointState, rel(topics.TRACKING_ERROR), qos)
        # the optional outputs are published while someone subscribes (looked up per step while
        # nobody does, about 2 us; forgotten at the watchdog's period once they leave)
        self._listened = {pub: False for pub in (self.pub_tau, self.pub_ref, self.pub_err)}
        self.sub = self.create_subscription(JointState, rel(topics.JOINT_STATES),
                                            guarded(self, self._answer), state_qos, raw=True)
        self._last_answer = None        # (stamp_ns, command bytes): re-sent for a repeated state
        self._q, self._qd = np.zeros(3), np.zeros(3)
        self.bad = 0
        self._state_timeout = p["state_timeout_s"]
        self._last_state = None
        self._silent = False
        # wall time: with use_sim_time a ROS timer would stop with /clock, i.e. with the plant
        from rclpy.clock import Clock, ClockType

        self._watch = self.create_timer(min(self._state_timeout / 4, 0.25),
                                        guarded(self, self._watchdog),
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))
        sim_time = self.get_parameter("use_sim_time").value
        self._rt_priority = 0 if sim_time else p["rt_priority"]
        c = self.core
        self.get_logger().info(f"controller '{c.spec.name}' ({c.spec.dim} parameters) from "
                               f"{c.gains_file}, derivative_start {c.derivative_start}, "
                               f"trajectory {c.trajectory.name}")

    def start(self) -> None:
        """Realtime scheduling for every thread of the node (not in lockstep: simulated time)."""
        if self._rt_priority:
            why = fifo_all_threads(self._rt_priority)
            if why:
                self.get_logger().warning(f"SCHED_FIFO refused ({why}): normal scheduling, expect "
                                          f"late answers on a loaded machine")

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

    def _watchdog(self):
        for pub in self._listened:
            self._listened[pub] = pub.get_subscription_count() > 0
        if self._last_state is None or self._silent:
            return
        quiet = time.monotonic() - self._last_state
        if quiet >= self._state_timeout:
            self._silent = True
            self.get_logger().warning(f"no joint state for {quiet:.1f} s (the plant stopped or went "
                                      f"away): waiting; a plant that starts again restarts the "
                                      f"controller")

    def _wanted(self, pub) -> bool:
        if not self._listened[pub]:
            self._listened[pub] = pub.get_subscription_count() > 0
        return self._listened[pub]

    def _read_state(self, data: bytes):
        """``(stamp_ns, q, qd)`` of a joint state, or None if it is malformed."""
        got = STATE_WIRE.decode(data, "sec", "nanosec", "position", "velocity")
        if got is not None:
            sec, nsec, q, qd = got
            if not all(map(math.isfinite, q + qd)):
                return None
            self._q[:], self._qd[:] = q, qd
            return sec * 1_000_000_000 + nsec, self._q, self._qd
        msg = deserialize_message(data, JointState)    # another layout (names in another order)
        qq = order_joint_state(msg)
        if qq is None:
            return None
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, *qq

    def _answer(self, data: bytes):
        now = time.monotonic()
        if self._silent:
            self._silent = False
            self.get_logger().info(f"joint states again after {now - self._last_state:.1f} s")
        self._last_state = now
        state = self._read_state(data)
        if state is None:
            self.bad += 1
            self.get_logger().warning(f"ignored a malformed joint state ({self.bad} so far)",
                                      throttle_duration_sec=1.0)
            return
        stamp, q, qd = state
        new, t, q_ref, qd_ref, qdd_ref = self.core.step(stamp, q, qd)
        if not new and self._last_answer is not None and self._last_answer[0] == stamp:
            self.pub_stamped.publish(self._last_answer[1])   # a plant re-sending its state
            return
        tau = self.core.tau
        sec, nsec = divmod(stamp, 1_000_000_000)
        cmd = STAMPED_COMMAND_WIRE.encode(sec=sec, nanosec=nsec, effort=(tau[0], tau[1], tau[2]))
        self.pub_stamped.publish(cmd)
        self._last_answer = (stamp, cmd)
        if self._wanted(self.pub_tau):
            self.pub_tau.publish(PLAIN_COMMAND_WIRE.encode(data=(tau[0], tau[1], tau[2])))
        if not new:
            return
        if self._wanted(self.pub_ref):
            self.pub_ref.publish(STATE_WIRE.encode(sec=sec, nanosec=nsec, position=q_ref, velocity=qd_ref,
                                            effort=qdd_ref))
        if self._wanted(self.pub_err):
            e, v = self.core.e, self.core.v
            self.pub_err.publish(STATE_WIRE.encode(sec=sec, nanosec=nsec, position=(e[0], e[1], e[2]),
                                            velocity=(v[0], v[1], v[2]),
                                            effort=(tau[0], tau[1], tau[2])))


def main(args=None) -> int:
    # rclpy's EventsExecutor driven by spin_once keeps up with 1 kHz (the default executor does not)
    return run_node(ControllerNode, prog="controller", args=args)


if __name__ == "__main__":
    sys.exit(main())
