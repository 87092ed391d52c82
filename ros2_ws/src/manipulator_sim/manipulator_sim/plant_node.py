"""``ros2 run manipulator_sim plant``: the simulated three-link arm as a ROS 2 node (a thin shell).

Every step is :func:`manipulator_sim.dynamics.plant_step` (saturation, disturbance, RK4), the function
the batch engine runs. The parameters are :data:`manipulator_sim.plant_config.PLANT_PARAMETERS`
(``ros2 param describe /plant <name>``); the lockstep protocol is :mod:`manipulator_sim.lockstep`;
the realtime loop is :mod:`manipulator_sim.realtime`. Two modes:

``realtime``
    A thread steps at ``rate_hz`` against absolute deadlines with the newest valid command held, and
    publishes the state after every step. Until the first valid command (at start and after a reset)
    it publishes the initial state at the rate without integrating, so the arm does not fall before a
    controller is there. The executor (EventsExecutor, main thread) handles commands, the reset service,
    parameters and the timing report.
``lockstep``
    The plant owns simulated time t_k = k h: it publishes ``/clock`` and the joint state of step k,
    takes exactly one command for step k (:mod:`manipulator_sim.lockstep`), steps and publishes k + 1.
    No wall clock is involved: the same commands give identical states.

Interfaces (relative names follow the node's namespace and remappings):

* publishes ``joint_states`` (sensor_msgs/JointState; effort = the torque that acted),
  ``/clock`` (lockstep), ``plant/timing`` (PlantTiming), ``/diagnostics``, ``arm_markers``
  (MarkerArray), ``robot_description`` (std_msgs/String, transient local, once);
* subscribes ``joint_torques`` (std_msgs/Float64MultiArray) and ``joint_torques_stamped``
  (sensor_msgs/JointState, stamp = the answered state's stamp, effort = torques);
* service ``reset_arm`` (manipulator_interfaces/srv/ResetArm).

Bad input (other than three values, NaN/Inf, unknown joint names) is refused, counted
(``rejected_commands`` in ``plant/timing``) and reported by a throttled warning; it never reaches the
integrator (realtime: the last valid command holds; lockstep: the plant keeps waiting). Divergence
(non-finite state or |velocity| > ``max_velocity``): the node logs an error, stops stepping, never
publishes the diverged state, turns ``/diagnostics`` to ERROR and stays up (``reset_arm`` starts a new
episode), or exits with code 1 under ``exit_on_done``. ``torque_limit`` and ``max_velocity`` may be
changed while running (``ros2 param set``): they apply from the next step.

Exit codes: 0 on SIGINT/SIGTERM or at the end of ``duration`` (``exit_on_done``), 1 on divergence
(``exit_on_done``), 2 for invalid parameters (the message names the parameter).
"""
from __future__ import annotations

import array
import enum
import gc
import sys
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from manipulator_common.runtime import guarded, run_node
from manipulator_interfaces.msg import PlantTiming
from manipulator_interfaces.srv import ResetArm

from . import topics
from .dynamics import plant_step
from .lockstep import TAKEN, CommandMatcher, check_torques, read_stamped
from .plant_config import PLANT_PARAMETERS, PlantConfig, parse_config, with_changes
from .realtime import DeadlineLoop, LoopStats


class Episode(enum.StrEnum):
    """The plant's episode state (its value is what /diagnostics shows)."""

    RUNNING = "running"
    WAITING = "waiting"   # no integration: before the first valid command, after a reset or a pause
    DONE = "done"
    DIVERGED = "diverged"


RUNNING, WAITING, DONE, DIVERGED = Episode.RUNNING, Episode.WAITING, Episode.DONE, Episode.DIVERGED


class PlantNode(Node):
    """The plant. Construct (raises :class:`ConfigError` for invalid parameters), :meth:`start`,
    spin, :meth:`stop` before destroying."""

    def __init__(self, **kwargs):
        super().__init__("plant", **kwargs)
        values = PLANT_PARAMETERS.declare(self, on_change=self._on_parameters)
        self.cfg: PlantConfig = parse_config(values)
        cfg = self.cfg
        self.exit_code = 0
        self.done = False              # the main loop should end (exit_on_done, step-thread failure)
        self._lock = threading.Lock()
        self._period_ns = int(round(1e9 / cfg.rate_hz))
        self._step_ns = 1e9 / cfg.rate_hz
        self._x = cfg.initial_state.copy()
        self._x_next = np.empty(6)
        self._tau_cmd = np.zeros(3)
        self._tau_applied = np.zeros(3)
        self._held = (0.0, 0.0, 0.0)
        self._k = 0
        self._state = WAITING          # both modes: no integration before the first valid command
        self.stats = LoopStats(self._period_ns)
        self.matcher = CommandMatcher()
        self.rejected = 0
        self.accepted = 0
        self.resends = 0
        self._last_publish = time.monotonic()
        self._last_command = None      # monotonic time of the last valid command (None: none yet)
        self._command_silent = False   # warned that commands stopped
        # warm the compiled step (loads numba's cache or compiles) before any timing matters
        plant_step(self._x, self._tau_cmd, 0.0, cfg.h, cfg.arm, cfg.torque_limit, cfg.disturbance_vector,
                   cfg.max_velocity, self._x_next, self._tau_applied)
        self._tau_applied[:] = 0.0

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        rel = topics.relative
        self._js = JointState()
        self._js.name = list(topics.JOINT_NAMES)
        self._js_pub = self.create_publisher(JointState, rel(topics.JOINT_STATES), reliable)
        self._clock_msg = Clock()
        self._clock_pub = (self.create_publisher(Clock, topics.CLOCK, reliable) if cfg.mode == "lockstep"
                           else None)
        self._timing_pub = self.create_publisher(PlantTiming, rel(topics.PLANT_TIMING), 10)
        self._diag_pub = (self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10) if cfg.diagnostics
                          else None)
        self._markers = None
        if cfg.marker_every:
            from visualization_msgs.msg import MarkerArray

            from .markers import ArmMarkerBuilder

            self._markers = ArmMarkerBuilder(cfg.arm_params, cfg.frame_id, cfg.marker_path_length)
            self._markers.build(self._x, add_to_path=False)  # compiles/loads the kinematics kernel now
            self._marker_pub = self.create_publisher(MarkerArray, rel(topics.ARM_MARKERS), 5)
        self._description_pub = None
        if cfg.robot_description:
            self._publish_robot_description()
        self._stamped_topic = self.resolve_topic_name(rel(topics.JOINT_TORQUES_STAMPED))
        self._cmd_sub = self.create_subscription(Float64MultiArray, rel(topics.JOINT_TORQUES),
                                                 guarded(self, self._on_plain), reliable)
        self._stamped_sub = self.create_subscription(JointState, rel(topics.JOINT_TORQUES_STAMPED),
                                                     guarded(self, self._on_stamped), reliable)
        self._reset_srv = self.create_service(ResetArm, "reset_arm", guarded(self, self._on_reset))
        self._timing_timer = self.create_timer(cfg.timing_period_s, guarded(self, self._publish_timing))
        if cfg.mode == "lockstep":
            self._watchdog = self.create_timer(min(cfg.lockstep_resend_s / 2, 0.05),
                                               guarded(self, self._lockstep_watchdog))
        self._command_watch = self.create_timer(min(cfg.command_timeout_s / 4, 0.25),
                                                guarded(self, self._command_watchdog))
        self._loop = None
        if cfg.mode == "realtime":
            self._loop = DeadlineLoop(self._period_ns, self._tick, cfg.rt_priority,
                                      self.get_logger().info, self.get_logger().warning, self._loop_failed)
        dist = "sin(100 t) on every joint for 2 <= t <= 6 s" if cfg.disturbance == "paper" else "none"
        self.get_logger().info(
            f"{cfg.mode} plant at {cfg.rate_hz:g} Hz (h = {cfg.h * 1e3:g} ms), q0 = {cfg.initial_state[:3].tolist()}, "
            f"masses = {list(cfg.arm_params.masses)}, lengths = {list(cfg.arm_params.lengths)}, "
            f"torque limit {cfg.torque_limit:g} N m, disturbance {dist}, max |velocity| {cfg.max_velocity:g} rad/s, "
            f"duration {'unlimited' if not cfg.n_steps else f'{cfg.duration:g} s ({cfg.n_steps} steps)'}")

    # -- life cycle ----------------------------------------------------------------------------
    def start(self) -> None:
        """Publish the initial state; in realtime start the step thread."""
        with self._lock:
            self._publish_state()
        if self._loop is not None:
            self._loop.start()

    def close(self) -> None:
        """Stop the step thread (before the node is destroyed)."""
        if self._loop is not None:
            self._loop.stop()

    def _loop_failed(self, exc) -> None:
        if not self.context.ok():
            return  # shutting down: the publishers' context is gone
        self.get_logger().error(f"step thread failed: {exc!r}")
        self.exit_code = 1
        self.done = True

    def _on_parameters(self, changes: dict):
        with self._lock:
            self.cfg = with_changes(self.cfg, changes)
        self.get_logger().info("parameters changed, effective from the next step: "
                               + ", ".join(f"{k} = {v}" for k, v in changes.items()))
        return None

    # -- publishing ----------------------------------------------------------------------------
    def _publish_robot_description(self) -> None:
        """The arm's URDF (from this plant's arm parameters), once, transient local: a subscriber that
        comes later (robot_state_publisher, the Foxglove bridge) still gets it."""
        from std_msgs.msg import String

        from .urdf import robot_description_message, robot_description_qos

        self._description_pub = self.create_publisher(String, topics.relative(topics.ROBOT_DESCRIPTION),
                                                      robot_description_qos())
        self._description_pub.publish(robot_description_message(self.cfg.arm_params))

    def _stamp(self, stamp) -> None:
        """Set ``stamp`` to the step's time: simulated (lockstep) or wall (realtime)."""
        ns = int(round(self._k * self._step_ns)) if self.cfg.mode == "lockstep" else time.time_ns()
        stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)

    def _publish_state(self) -> None:
        """Publish the current state (lockstep: /clock first, then wait for its command). The caller
        holds the lock."""
        js = self._js
        self._stamp(js.header.stamp)
        x = self._x
        js.position = array.array("d", (x[0], x[1], x[2]))
        js.velocity = array.array("d", (x[3], x[4], x[5]))
        ta = self._tau_applied
        js.effort = array.array("d", (ta[0], ta[1], ta[2]))
        if self._clock_pub is not None:
            st = js.header.stamp
            self._clock_msg.clock.sec, self._clock_msg.clock.nanosec = st.sec, st.nanosec
            self._clock_pub.publish(self._clock_msg)
            if self._state == WAITING:
                self.matcher.wait_for(st.sec * 1_000_000_000 + st.nanosec)
        self._js_pub.publish(js)
        self._last_publish = time.monotonic()

    # -- stepping ------------------------------------------------------------------------------
    def _step(self, tau) -> bool:
        """One plant step from step k with command ``tau``; publishes k + 1. Returns False when the
        episode ended (diverged or duration reached). The caller holds the lock."""
        cfg = self.cfg
        cmd = self._tau_cmd
        cmd[0], cmd[1], cmd[2] = tau
        ok = plant_step(self._x, cmd, self._k * cfg.h, cfg.h, cfg.arm, cfg.torque_limit,
                        cfg.disturbance_vector, cfg.max_velocity, self._x_next, self._tau_applied)
        if not ok:
            self._diverged()
            return False
        self._x, self._x_next = self._x_next, self._x
        self._k += 1
        if cfg.n_steps and self._k >= cfg.n_steps:
            self._state = DONE
            self.matcher.stop()
        self._publish_state()
        if self._markers is not None and self._k % cfg.marker_every == 0:
            self._marker_pub.publish(self._markers.build(self._x, self._js.header.stamp))
        if self._state == DONE:
            self.get_logger().info(f"episode finished: t = {self._k * cfg.h:g} s after {self._k} steps "
                                   f"(duration {cfg.duration:g} s); stepping stopped")
            if cfg.exit_on_done:
                self.done = True
            return False
        return True

    def _diverged(self) -> None:
        cfg = self.cfg
        xn = self._x_next
        why = ("the new state is not finite" if not np.all(np.isfinite(xn)) else
               f"|joint velocity| {np.max(np.abs(xn[3:])):.4g} rad/s exceeds max_velocity = {cfg.max_velocity:g} rad/s")
        self._state = DIVERGED
        self.matcher.stop()
        self.get_logger().error(
            f"episode diverged at t = {self._k * cfg.h:.6g} s (step {self._k} -> {self._k + 1}): {why}; "
            f"stepping stopped and the diverged state is not published. Call the reset_arm service to "
            f"start a new episode.")
        if cfg.exit_on_done:
            self.exit_code = 1
            self.done = True

    def _tick(self, now_ns: int) -> None:
        """One period of the realtime loop (step thread)."""
        with self._lock:
            if self._state == RUNNING:
                self.stats.record(now_ns)
                self._step(self._held)
            else:
                self.stats.break_chain()
                if self._state == WAITING:  # the initial state, at the rate, until a command
                    self._publish_state()

    # -- callbacks -----------------------------------------------------------------------------
    def _reject(self, why: str) -> None:
        self.rejected += 1
        hold = ("still waiting for a valid command for the current step" if self.cfg.mode == "lockstep"
                else "the last valid command holds")
        self.get_logger().warning(f"rejected torque command ({why}); {hold} "
                                  f"[{self.rejected} rejected so far]", throttle_duration_sec=1.0)

    def _command_watchdog(self) -> None:
        """Say so once when the commands stop while the episode runs (the controller died), and when
        they come back."""
        if self._last_command is None or self._state in (DONE, DIVERGED):
            return
        quiet = time.monotonic() - self._last_command
        if quiet >= self.cfg.command_timeout_s and not self._command_silent:
            self._command_silent = True
            if self.cfg.mode == "realtime":
                with self._lock:
                    if self._state == RUNNING:
                        self._state = WAITING   # the state holds, published at the rate, until commands
                what = f"pausing the simulation at t = {self._k * self.cfg.h:.3f} s (the state holds) until commands come back"
            else:
                what = f"waiting for the command of step {self._k}"
            self.get_logger().warning(f"no torque command for {quiet:.1f} s (the controller stopped or went "
                                      f"away): {what}")

    def _take(self, tau) -> None:
        """A valid command: realtime -> hold it; lockstep -> the caller decided it is this step's."""
        now = time.monotonic()
        if self._command_silent:
            self._command_silent = False
            self.get_logger().info(f"torque commands again after {now - self._last_command:.1f} s")
        self._last_command = now
        self.accepted += 1
        if self.cfg.mode == "realtime":
            self._held = tau
            if self._state == WAITING:
                with self._lock:
                    if self._state == WAITING:
                        self._state = RUNNING
                        if self._k == 0:
                            self.get_logger().info("first command received: integrating")
            return
        with self._lock:
            self.stats.record(time.monotonic_ns(), count_overruns=False)
            self._step(tau)

    def _on_plain(self, msg) -> None:
        tau = check_torques(msg.data)
        if type(tau) is str:
            self._reject(tau)
            return
        if self.cfg.mode == "realtime" or self.matcher.offer_plain(self._stamped_publishers()) == TAKEN:
            self._take(tau)

    def _stamped_publishers(self) -> int:
        if self.matcher.stamped_seen or not self.matcher.waiting:
            return 0  # decided without asking the graph
        return self.count_publishers(self._stamped_topic)

    def _on_stamped(self, msg) -> None:
        stamp, tau = read_stamped(msg)
        if type(tau) is str:
            self._reject(tau)
            return
        if self.cfg.mode == "realtime" or self.matcher.offer_stamped(stamp) == TAKEN:
            self._take(tau)

    def _lockstep_watchdog(self) -> None:
        if self._state == WAITING and time.monotonic() - self._last_publish >= self.cfg.lockstep_resend_s:
            with self._lock:
                self.resends += 1
                self.stats.set_overruns(self.resends)
                self._publish_state()

    def _on_reset(self, request, response):
        try:
            pos = np.asarray(request.position, dtype=np.float64)
            vel = np.asarray(request.velocity, dtype=np.float64) if len(request.velocity) else np.zeros(3)
        except (TypeError, ValueError):
            response.success, response.message = False, "position and velocity must be numbers"
            return response
        if pos.shape != (3,):
            response.success, response.message = False, f"position must have 3 values, got {pos.size}"
        elif vel.shape != (3,):
            response.success, response.message = False, f"velocity must have 3 values or none, got {vel.size}"
        elif not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
            response.success, response.message = False, "position and velocity must be finite"
        elif np.any(np.abs(vel) > self.cfg.max_velocity):
            response.success, response.message = False, f"|velocity| must be <= max_velocity = {self.cfg.max_velocity:g}"
        else:
            with self._lock:
                self._x[:3], self._x[3:] = pos, vel
                self._k = 0
                self._held = (0.0, 0.0, 0.0)
                self._tau_applied[:] = 0.0
                self._last_command = None
                self._command_silent = False
                self._state = WAITING
                self.matcher.stamped_seen = False
                self.stats.break_chain()
                if self._markers is not None:
                    self._markers.clear_path()
                self._publish_state()
            response.success = True
            response.message = f"reset to position {pos.tolist()}, velocity {vel.tolist()}, t = 0"
            self.get_logger().info(response.message)
        if not response.success:
            self.get_logger().warning(f"reset_arm refused: {response.message}")
        return response

    def _publish_timing(self) -> None:
        window_s, rate, mean_ms, p99_ms, max_ms, steps, overruns = self.stats.take_window()
        now = self.get_clock().now().to_msg()
        m = PlantTiming()
        m.stamp = now
        m.mode = self.cfg.mode
        m.steps = steps
        m.window_s = window_s
        m.achieved_rate_hz = rate
        m.mean_period_ms, m.p99_period_ms, m.max_period_ms = mean_ms, p99_ms, max_ms
        m.overruns = overruns
        m.rejected_commands = self.rejected
        self._timing_pub.publish(m)
        if self._diag_pub is not None:
            self._publish_diagnostics(now, m)

    def _publish_diagnostics(self, now, m) -> None:
        st = DiagnosticStatus()
        st.name = "plant: step loop"
        st.hardware_id = "manipulator_sim"
        state = self._state
        if state == DIVERGED:
            st.level, st.message = DiagnosticStatus.ERROR, "episode diverged; call reset_arm"
        elif self.cfg.mode == "realtime" and state == RUNNING and m.achieved_rate_hz < 0.99 * self.cfg.rate_hz:
            st.level, st.message = DiagnosticStatus.WARN, f"rate {m.achieved_rate_hz:.1f} Hz below {self.cfg.rate_hz:g} Hz"
        else:
            st.level, st.message = DiagnosticStatus.OK, state
        kv = {
            "mode": m.mode, "state": state, "step": self._k, "sim_time_s": f"{self._k * self.cfg.h:.6f}",
            "steps_total": m.steps, "achieved_rate_hz": f"{m.achieved_rate_hz:.2f}",
            "mean_period_ms": f"{m.mean_period_ms:.4f}", "p99_period_ms": f"{m.p99_period_ms:.4f}",
            "max_period_ms": f"{m.max_period_ms:.4f}", "overruns": m.overruns,
            "resyncs": self._loop.resyncs if self._loop is not None else 0,
            "accepted_commands": self.accepted, "rejected_commands": self.rejected,
            "stale_commands": self.matcher.stale, "ignored_commands": self.matcher.ignored,
            "resends": self.resends,
        }
        st.values = [KeyValue(key=k, value=str(v)) for k, v in kv.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = now
        self._diag_pub.publish(arr)


def main(args=None) -> int:
    def make_node():
        node = PlantNode()
        if node.cfg.mode == "realtime":
            sys.setswitchinterval(5e-4)  # bound the step thread's wait for the GIL
        gc.collect()
        gc.freeze()  # start-up objects out of the collector's way (shorter gen-2 pauses)
        return node

    # drain: let the last messages reach their subscribers after the episode ended by itself
    return run_node(make_node, prog="plant", args=args, drain_s=0.3)


if __name__ == "__main__":
    sys.exit(main())
