"""The controller node's core without rclpy: its parameters and :class:`ControllerCore`.

:class:`ControllerCore` does everything the node does per joint state (time from the stamps, the
reference, :func:`nn_pid_controller.feedback.control_step`); tests and the node use it alike. The
time and missed-state rules are in ``docs/controllers.md`` ("The controller node").
"""
from __future__ import annotations

import numpy as np

from manipulator_common.parameters import ConfigError, Param, ParameterTable
from manipulator_sim import topics
from manipulator_sim.dynamics import DEFAULT_TORQUE_LIMIT, ArmParams
from manipulator_sim.trajectories import load_trajectory

from .controllers import CONTROLLERS, DERIVATIVE_START, get_spec
from .feedback import control_kernels
from .gains import default_gains_path, gains_parameter_names, load_gains


def _trajectory_ok(spec: str) -> None:
    load_trajectory(spec)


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
          "'' = the defaults", check=ArmParams.check_file),
    Param("torque_limit", "double", DEFAULT_TORQUE_LIMIT, "commands are saturated at +/- this (N m)",
          read_only=False, range=(0.0, float("inf")), exclusive_low=True),
    Param("rate_hz", "double", 1000.0, "control rate (Hz): h = 1 / rate_hz", range=(0.0, 100000.0),
          exclusive_low=True),
    Param("rt_priority", "integer", 45, "SCHED_FIFO priority of the node's threads (DDS's "
          "included) in realtime, below the plant's step thread; 0 = normal scheduling (refused "
          "without the privilege: a warning)", range=(0, 99)),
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


class StepClock:
    """The controller's step index and sample interval from the stamps of the states it answers.

    k = round((stamp - first stamp) / h); a state's sample interval is n = k - k_last periods
    (at least 1, at most :data:`MAX_GAP_STEPS`). A stamp equal to the last one is no new state (a
    plant re-sending it); a lower one restarts the clock (a reset). The node and the batch engine
    (:func:`steps_from_stamps`, for the loop model's stamps) use this same rule.
    """

    def __init__(self, h_ns: int):
        self.h_ns = int(h_ns)
        self.reset()

    def reset(self) -> None:
        self.t0_ns = self.last_ns = self.last_k = None

    def advance(self, stamp_ns: int) -> tuple:
        """``(new, restarted, k, n)`` for the state stamped ``stamp_ns``."""
        if self.last_ns is not None and stamp_ns == self.last_ns:
            return False, False, self.last_k, 0
        restarted = self.last_ns is not None and stamp_ns < self.last_ns
        if restarted or self.t0_ns is None:
            self.t0_ns, self.last_k = stamp_ns, None
        self.last_ns = stamp_ns
        k = int(round((stamp_ns - self.t0_ns) / self.h_ns))
        n = 1 if self.last_k is None else min(max(k - self.last_k, 1), MAX_GAP_STEPS)
        self.last_k = k
        return True, restarted, k, n


def steps_from_stamps(stamps_ns, h_ns: int):
    """``(k, n)`` arrays: :class:`StepClock`'s step index and sample interval for every stamp of a
    strictly increasing sequence (what the node derives from a realtime plant's stamps).
    """
    clock = StepClock(h_ns)
    k = np.empty(len(stamps_ns), dtype=np.int64)
    n = np.empty(len(stamps_ns), dtype=np.int64)
    for i, st in enumerate(stamps_ns):
        _, _, k[i], n[i] = clock.advance(int(st))
    return k, n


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
        self._control_step = control_kernels(self.spec)[1]
        # compile / load the step now, not in the first message's callback
        self._control_step(self.spec.cid, self.params, self.spec.init_state(self.derivative_start), np.zeros(3),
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
        self.clock = StepClock(self.h_ns)
        self._ref_k0, self._ref = -(1 << 62), None
        self.steps = 0
        self.missed = 0

    def step(self, stamp_ns: int, q, qd):
        """Returns (is_new_step, t, q_ref, qd_ref, qdd_ref). The results are in self.e/v/tau."""
        new, restarted, k, n = self.clock.advance(stamp_ns)
        if not new:
            return False, None, None, None, None
        if restarted:
            self.state = self.spec.init_state(self.derivative_start)
            self.steps = self.missed = 0
        self.missed += n - 1
        q_ref, qd_ref, qdd_ref = self.reference(k)
        self._control_step(self.spec.cid, self.params, self.state,
                           np.ascontiguousarray(q, dtype=np.float64),
                           np.ascontiguousarray(qd, dtype=np.float64), q_ref, qdd_ref, n * self.h,
                           self.arm_nominal, self.torque_limit, self.e, self.v, self.tau)
        self.steps += 1
        return True, k * self.h, q_ref, qd_ref, qdd_ref

    #: Steps of the reference evaluated at once (one vectorized call, as the engine samples it).
    REFERENCE_BLOCK = 1000

    def reference(self, k: int):
        """``(q_ref, qd_ref, qdd_ref)`` at t = k h, from a block of :data:`REFERENCE_BLOCK`
        steps evaluated together (``Trajectory.evaluate`` on k h, the engine's times).
        """
        k0 = self._ref_k0
        if not (k0 <= k < k0 + self.REFERENCE_BLOCK):
            k0 = self._ref_k0 = k
            t = np.arange(k, k + self.REFERENCE_BLOCK, dtype=np.float64) * self.h
            self._ref = self.trajectory.evaluate(t)
        i = k - k0
        return self._ref[0][i], self._ref[1][i], self._ref[2][i]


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
