"""The simulated three-link arm as a ROS 2 node: ``ros2 run manipulator_sim plant``.

Every step is :func:`manipulator_sim.dynamics.plant_step` (saturation, disturbance, RK4), the same
function the batch engine runs. Two modes:

``realtime``
    A dedicated thread steps at ``rate_hz`` against absolute deadlines of the monotonic clock
    (``clock_nanosleep(TIMER_ABSTIME)``), with the latest valid command held, and publishes the new
    state after every step. Until the first valid command (at start and after a reset) it publishes
    the initial state at the rate without integrating, so the arm does not fall before a controller
    is there. The step thread asks for SCHED_FIFO (``rt_priority``, default 50, as ros2_control's
    controller manager does) and runs with normal scheduling, with a warning, where that is
    refused. The executor (``rclpy.experimental.EventsExecutor`` driven by a ``spin_once`` loop)
    handles the command subscription, the reset service and the 1 Hz timing report in the main
    thread. A late step is caught up (the simulated time keeps pace with the
    wall clock); after more than 50 ms behind, the schedule is restarted instead.
``lockstep``
    The plant owns the simulated time t_k = k h (h = 1 / rate_hz). It publishes ``/clock`` and the
    JointState of step k, waits for the command for step k, applies it for one step, and publishes
    step k + 1. No wall clock is involved: two runs with the same commands give identical states.

Command matching in lockstep (the convention a controller follows; see also ``docs/plant.md``):

1. For step k the plant publishes ``/clock`` = t_k, then ``joint_states`` with ``header.stamp`` = t_k
   (t_k = k / rate_hz exactly, in integer nanoseconds: ``step_stamp_ns``).
2. The controller answers with ``std_msgs/Float64MultiArray`` on ``joint_torques``: ``data`` = the 3
   joint torques, and SHOULD tag the answer with the stamp it answers:
   ``layout.dim[0].label = "stamp:<sec>.<nanosec, 9 digits>"`` (:func:`command_tag`; size 3,
   stride 3). :func:`make_command` builds such a message.
3. A tagged command is taken for step k iff its tag equals step k's stamp; a tag of another step is
   ignored (counted as stale). An untagged command is taken for step k if it is the first valid
   command received while the plant waits for step k.
4. Exactly one command is taken per step; then the plant steps and publishes k + 1 (and waits for
   a command for k + 1). An untagged client must therefore answer every JointState exactly once.
   Commands received while the plant does not wait (episode finished or diverged) are ignored.
5. If no command is taken within ``lockstep_resend_s`` of publishing step k, the plant publishes
   step k again, same stamp and state (lost message, late-joining controller). A controller must
   therefore treat a JointState whose stamp equals the one it last answered as a duplicate: answer
   it again with the same (cached) command, without advancing its own state. A stamp lower than the
   last one means the plant was reset (k = 0): restart the controller's state.

Bad input: a command with other than exactly 3 values or with a NaN/Inf is rejected, counted
(``rejected_commands`` in ``/plant/timing``) and reported by a throttled warning; it never reaches the
integrator (realtime: the last valid command holds; lockstep: the plant keeps waiting).

Divergence: when ``plant_step`` reports a non-finite state or |joint velocity| > ``max_velocity``,
the node logs an error, stops stepping and publishes nothing more on ``joint_states`` (the diverged
state is never published); ``/diagnostics`` turns to ERROR. The node stays up: ``reset_arm`` starts a
new episode. With ``exit_on_done:=true`` it exits with code 1 instead.

Exit codes: 0 on SIGINT/SIGTERM or at the end of ``duration`` (``exit_on_done``), 1 on divergence
(``exit_on_done``), 2 for invalid parameters (the message names the parameter).
"""
from __future__ import annotations

import array
import ctypes
import gc
import math
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np

from .dynamics import DEFAULT_MAX_VELOCITY, DEFAULT_TORQUE_LIMIT, ArmParams, plant_step
from .scenarios import Disturbance

JOINT_NAMES = ("joint1", "joint2", "joint3")
MODES = ("realtime", "lockstep")
#: Prefix of the stamp tag in ``layout.dim[0].label`` of a lockstep command.
TAG_PREFIX = "stamp:"

#: Parameters and their defaults (types are checked by :func:`parse_config`, not by rclpy, so that
#: ``rate_hz:=500`` works as well as ``rate_hz:=500.0``).
PARAMETER_DEFAULTS = {
    "mode": "realtime",
    "rate_hz": 1000.0,
    "initial_position": [0.0, -0.7, -1.0],
    "arm_params_file": "",
    "torque_limit": DEFAULT_TORQUE_LIMIT,
    "disturbance": "none",
    "payload_scale": 1.0,
    "max_velocity": DEFAULT_MAX_VELOCITY,
    "duration": 0.0,
    "marker_rate_hz": 30.0,
    "marker_path_length": 200,
    "frame_id": "world",
    "lockstep_resend_s": 0.2,
    "timing_period_s": 1.0,
    "diagnostics": True,
    "exit_on_done": False,
    "rt_priority": 50,
}


# ----------------------------------------------------------------------------------------------
# The lockstep convention, as functions (the controller node can import these)
# ----------------------------------------------------------------------------------------------

def step_stamp_ns(k: int, rate_hz: float) -> int:
    """Stamp (integer ns) of lockstep step k: round(k / rate_hz * 1e9)."""
    return int(round(k * (1e9 / rate_hz)))


def command_tag(sec: int, nanosec: int) -> str:
    """The tag a controller puts in ``layout.dim[0].label`` to answer the JointState stamped
    (sec, nanosec): ``"stamp:<sec>.<nanosec:09d>"``."""
    return f"{TAG_PREFIX}{int(sec)}.{int(nanosec):09d}"


def make_command(tau, stamp=None):
    """A ``Float64MultiArray`` torque command; tagged with ``stamp`` (a ``builtin_interfaces/Time``,
    e.g. the answered JointState's ``header.stamp``) when given."""
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    msg = Float64MultiArray()
    msg.data = array.array("d", [float(v) for v in tau])
    label = command_tag(stamp.sec, stamp.nanosec) if stamp is not None else "joints"
    msg.layout.dim = [MultiArrayDimension(label=label, size=len(msg.data), stride=len(msg.data))]
    return msg


# ----------------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------------

class ConfigError(ValueError):
    """An invalid parameter; ``param`` is its name."""

    def __init__(self, param: str, message: str):
        super().__init__(f"invalid parameter '{param}': {message}")
        self.param = param


@dataclass
class PlantConfig:
    mode: str
    rate_hz: float
    h: float
    initial_state: np.ndarray
    arm_params: ArmParams
    arm: np.ndarray
    torque_limit: float
    disturbance: np.ndarray
    disturbance_name: str
    payload_scale: float
    max_velocity: float
    duration: float
    n_steps: int            # 0 = unlimited
    marker_rate_hz: float
    marker_every: int       # steps between marker arrays (0 = off)
    marker_path_length: int
    frame_id: str
    lockstep_resend_s: float
    timing_period_s: float
    diagnostics: bool
    exit_on_done: bool
    rt_priority: int        # SCHED_FIFO priority of the realtime step thread (0 = normal scheduling)
                            # tried at start; without the privilege: a warning, normal scheduling


def _number(values, name, *, low=None, low_inclusive=False, integer=False):
    v = values[name]
    if isinstance(v, bool) or isinstance(v, str) or v is None:
        raise ConfigError(name, f"must be a number, got {v!r}")
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ConfigError(name, f"must be finite, got {f}")
    if low is not None:
        if low_inclusive and f < low:
            raise ConfigError(name, f"must be >= {low}, got {v!r}")
        if not low_inclusive and f <= low:
            raise ConfigError(name, f"must be > {low}, got {v!r}")
    if integer:
        if f != int(f):
            raise ConfigError(name, f"must be an integer, got {v!r}")
        return int(f)
    return f


def _bool(values, name):
    v = values[name]
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.lower() in ("true", "false"):
        return v.lower() == "true"
    raise ConfigError(name, f"must be true or false, got {v!r}")


def parse_config(values: dict) -> PlantConfig:
    """Validate parameter values (a dict like :data:`PARAMETER_DEFAULTS`); raises :class:`ConfigError`
    naming the first invalid parameter."""
    values = {**PARAMETER_DEFAULTS, **values}
    mode = values["mode"]
    if mode not in MODES:
        raise ConfigError("mode", f"must be one of {', '.join(MODES)}, got {mode!r}")
    rate_hz = _number(values, "rate_hz", low=0.0)
    if rate_hz > 100_000:
        raise ConfigError("rate_hz", f"must be <= 100000, got {rate_hz}")

    q0 = values["initial_position"]
    try:
        if isinstance(q0, str):
            raise TypeError
        q0 = np.asarray([float(v) for v in q0], dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError("initial_position", f"must be a list of 3 numbers, got {q0!r}") from None
    if q0.shape != (3,):
        raise ConfigError("initial_position", f"must have 3 values (one per joint), got {q0.size}")
    if not np.all(np.isfinite(q0)):
        raise ConfigError("initial_position", f"must be finite, got {q0.tolist()}")

    path = values["arm_params_file"]
    if not isinstance(path, str):
        raise ConfigError("arm_params_file", f"must be a file name, got {path!r}")
    try:
        arm_params = ArmParams.from_yaml(path) if path else ArmParams()
    except ValueError as exc:
        raise ConfigError("arm_params_file", str(exc)) from None
    payload_scale = _number(values, "payload_scale", low=0.0)
    try:
        arm_params = arm_params.with_payload_scale(payload_scale)
    except ValueError as exc:
        raise ConfigError("payload_scale", str(exc)) from None

    torque_limit = _number(values, "torque_limit", low=0.0)
    dname = values["disturbance"]
    if dname not in ("none", "paper"):
        raise ConfigError("disturbance", f"must be 'none' or 'paper' (sin(100 t) N m on every joint for "
                                         f"2 <= t <= 6 s), got {dname!r}")
    dist = Disturbance.from_value(dname).as_array()
    max_velocity = _number(values, "max_velocity", low=0.0)
    duration = _number(values, "duration", low=0.0, low_inclusive=True)
    n_steps = int(math.ceil(duration * rate_hz - 1e-9)) if duration > 0 else 0
    if duration > 0 and n_steps < 1:
        n_steps = 1
    marker_rate_hz = _number(values, "marker_rate_hz", low=0.0, low_inclusive=True)
    marker_every = max(1, int(round(rate_hz / marker_rate_hz))) if marker_rate_hz > 0 else 0
    path_len = _number(values, "marker_path_length", low=0, low_inclusive=True, integer=True)
    frame_id = values["frame_id"]
    if not isinstance(frame_id, str) or not frame_id:
        raise ConfigError("frame_id", f"must be a non-empty string, got {frame_id!r}")
    resend = _number(values, "lockstep_resend_s", low=0.0)
    timing = _number(values, "timing_period_s", low=0.0)
    return PlantConfig(
        mode=mode, rate_hz=rate_hz, h=1.0 / rate_hz,
        initial_state=np.concatenate([q0, np.zeros(3)]),
        arm_params=arm_params, arm=arm_params.as_array(), torque_limit=torque_limit,
        disturbance=dist, disturbance_name=dname, payload_scale=payload_scale,
        max_velocity=max_velocity, duration=duration, n_steps=n_steps,
        marker_rate_hz=marker_rate_hz, marker_every=marker_every, marker_path_length=path_len,
        frame_id=frame_id, lockstep_resend_s=resend, timing_period_s=timing,
        diagnostics=_bool(values, "diagnostics"), exit_on_done=_bool(values, "exit_on_done"),
        rt_priority=_rt_priority(values),
    )


def _rt_priority(values) -> int:
    p = _number(values, "rt_priority", low=0, low_inclusive=True, integer=True)
    if p > 99:
        raise ConfigError("rt_priority", f"must be 0 (normal scheduling) or a SCHED_FIFO priority 1..99, got {p}")
    return p


def check_command(data):
    """``(tau1, tau2, tau3)`` if ``data`` is a valid command, else a string saying why not."""
    n = len(data)
    if n != 3:
        return "empty" if n == 0 else f"{n} values instead of 3"
    a, b, c = data
    if math.isfinite(a) and math.isfinite(b) and math.isfinite(c):
        return (float(a), float(b), float(c))
    return "non-finite value (NaN or Inf)"


# ----------------------------------------------------------------------------------------------
# Sleeping to absolute deadlines, timing statistics
# ----------------------------------------------------------------------------------------------

class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


_CLOCK_MONOTONIC = 1
_TIMER_ABSTIME = 1
_PR_SET_TIMERSLACK = 29
try:
    _libc = ctypes.CDLL(None, use_errno=True)
    _clock_nanosleep = _libc.clock_nanosleep
    _clock_nanosleep.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.POINTER(_Timespec), ctypes.c_void_p]
    _clock_nanosleep.restype = ctypes.c_int
except (OSError, AttributeError):  # pragma: no cover - not Linux
    _libc = None
    _clock_nanosleep = None


def sleep_until(deadline_ns: int, _ts=_Timespec()) -> None:
    """Sleep until ``time.monotonic_ns() >= deadline_ns`` (CLOCK_MONOTONIC, absolute; releases the
    GIL). Not reentrant (shares one timespec): call from one thread."""
    if _clock_nanosleep is not None:
        _ts.tv_sec, _ts.tv_nsec = divmod(deadline_ns, 1_000_000_000)
        while _clock_nanosleep(_CLOCK_MONOTONIC, _TIMER_ABSTIME, ctypes.byref(_ts), None) == 4:  # EINTR
            pass
    else:  # pragma: no cover
        d = deadline_ns - time.monotonic_ns()
        if d > 0:
            time.sleep(d / 1e9)


def _set_timer_slack(ns: int = 1000) -> None:
    """Tighter wake-ups for the calling thread (Linux default slack: 50 us)."""
    if _libc is not None:
        try:
            _libc.prctl(_PR_SET_TIMERSLACK, ctypes.c_ulong(ns), 0, 0, 0)
        except (AttributeError, OSError):  # pragma: no cover
            pass


class LoopStats:
    """Periods between consecutive steps (ns) over a reporting window, plus counters since start."""

    def __init__(self, nominal_period_ns: int):
        self.overrun_ns = int(1.5 * nominal_period_ns)
        self.periods = []
        self.last = None
        self.window_start = time.monotonic_ns()
        self.steps_total = 0
        self.window_steps = 0
        self.overruns = 0

    def record(self, now_ns: int, count_overruns: bool = True) -> None:
        if self.last is not None:
            d = now_ns - self.last
            self.periods.append(d)
            if count_overruns and d > self.overrun_ns:
                self.overruns += 1
        self.last = now_ns
        self.steps_total += 1
        self.window_steps += 1

    def break_chain(self) -> None:
        """The next step does not follow the previous one (start, reset, pause)."""
        self.last = None

    def take_window(self):
        """(window_s, rate_hz, mean_ms, p99_ms, max_ms) of the window now ending; starts a new one."""
        now = time.monotonic_ns()
        periods, self.periods = self.periods, []
        steps, self.window_steps = self.window_steps, 0
        window_s = max((now - self.window_start) / 1e9, 1e-9)
        self.window_start = now
        if periods:
            p = np.asarray(periods, dtype=np.float64) / 1e6
            return window_s, steps / window_s, float(p.mean()), float(np.percentile(p, 99)), float(p.max())
        return window_s, steps / window_s, 0.0, 0.0, 0.0


# ----------------------------------------------------------------------------------------------
# The node
# ----------------------------------------------------------------------------------------------

import rclpy  # noqa: E402  (the pure helpers above import without rclpy being initialized)
from builtin_interfaces.msg import Time  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue  # noqa: E402
from manipulator_interfaces.msg import PlantTiming  # noqa: E402
from manipulator_interfaces.srv import ResetArm  # noqa: E402
from rcl_interfaces.msg import ParameterDescriptor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

# episode states
RUNNING, WAITING, DONE, DIVERGED = "running", "waiting", "done", "diverged"

_IGNORED_PARAMETERS = {"use_sim_time", "start_type_description_service"}


class PlantNode(Node):
    """The plant. Construct, then :meth:`start`; :meth:`stop` before destroying."""

    def __init__(self, **kwargs):
        super().__init__("plant", **kwargs)
        self.exit_code = 0
        self.finished = False          # main loop should end (exit_on_done)
        self._stop_event = threading.Event()
        self._thread = None

    # -- set-up --------------------------------------------------------------------------------
    def configure(self) -> PlantConfig:
        """Declare and validate the parameters (raises :class:`ConfigError`), create the interfaces."""
        desc = ParameterDescriptor(dynamic_typing=True)
        for name, default in PARAMETER_DEFAULTS.items():
            self.declare_parameter(name, default, desc)
        overrides = getattr(self, "_parameter_overrides", {}) or {}
        for name in sorted(overrides):
            if name not in PARAMETER_DEFAULTS and name not in _IGNORED_PARAMETERS \
                    and not name.startswith("qos_overrides."):
                self.get_logger().warning(f"ignoring unknown parameter '{name}' "
                                          f"(known: {', '.join(PARAMETER_DEFAULTS)})")
        values = {name: self.get_parameter(name).value for name in PARAMETER_DEFAULTS}
        cfg = self.cfg = parse_config(values)

        self._period_ns = int(round(1e9 / cfg.rate_hz))
        self._step_ns = 1e9 / cfg.rate_hz
        self._x = cfg.initial_state.copy()
        self._x_next = np.empty(6)
        self._tau_cmd = np.zeros(3)
        self._tau_applied = np.zeros(3)
        self._held = (0.0, 0.0, 0.0)
        self._k = 0
        self._state = WAITING  # both modes: no integration before the first valid command
        self._lock = threading.Lock()
        self.stats = LoopStats(self._period_ns)
        self.rejected = 0
        self.stale = 0
        self.ignored = 0
        self.resends = 0
        self.resyncs = 0
        self.accepted = 0
        self._last_publish = time.monotonic()
        self._expected_tag = ""
        # warm the compiled step (loads numba's cache or compiles) before any timing matters
        plant_step(self._x, self._tau_cmd, 0.0, cfg.h, cfg.arm, cfg.torque_limit, cfg.disturbance,
                   cfg.max_velocity, self._x_next, self._tau_applied)
        self._tau_applied[:] = 0.0

        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self._js = JointState()
        self._js.name = list(JOINT_NAMES)
        self._js_pub = self.create_publisher(JointState, "joint_states", reliable)
        self._clock_msg = Clock()
        self._clock_pub = self.create_publisher(Clock, "/clock", reliable) if cfg.mode == "lockstep" else None
        self._timing_pub = self.create_publisher(PlantTiming, "plant/timing", 10)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10) if cfg.diagnostics else None
        self._markers = None
        if cfg.marker_every:
            from visualization_msgs.msg import MarkerArray

            from .markers import ArmMarkerBuilder

            self._markers = ArmMarkerBuilder(cfg.arm_params, cfg.frame_id, cfg.marker_path_length)
            self._markers.build(self._x, add_to_path=False)  # compiles/loads the kinematics kernel now
            self._marker_pub = self.create_publisher(MarkerArray, "arm_markers", 5)
        cb = self._on_command_lockstep if cfg.mode == "lockstep" else self._on_command_realtime
        self._cmd_sub = self.create_subscription(Float64MultiArray, "joint_torques", cb, reliable)
        self._reset_srv = self.create_service(ResetArm, "reset_arm", self._on_reset)
        self._timing_timer = self.create_timer(cfg.timing_period_s, self._publish_timing)
        if cfg.mode == "lockstep":
            self._watchdog = self.create_timer(min(cfg.lockstep_resend_s / 2, 0.05), self._lockstep_watchdog)
        dist = "sin(100 t) on every joint for 2 <= t <= 6 s" if cfg.disturbance_name == "paper" else "none"
        self.get_logger().info(
            f"{cfg.mode} plant at {cfg.rate_hz:g} Hz (h = {cfg.h * 1e3:g} ms), q0 = {cfg.initial_state[:3].tolist()}, "
            f"masses = {list(cfg.arm_params.masses)}, lengths = {list(cfg.arm_params.lengths)}, "
            f"torque limit {cfg.torque_limit:g} N m, disturbance {dist}, max |velocity| {cfg.max_velocity:g} rad/s, "
            f"duration {'unlimited' if not cfg.n_steps else f'{cfg.duration:g} s ({cfg.n_steps} steps)'}")
        return cfg

    def start(self) -> None:
        """Publish the initial state; in realtime start the step thread."""
        with self._lock:
            self._publish_state()
        if self.cfg.mode == "realtime":
            self._thread = threading.Thread(target=self._realtime_loop, name="plant-step", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop_event.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None

    # -- publishing ----------------------------------------------------------------------------
    def _stamp(self, stamp: Time) -> None:
        """Set ``stamp`` to the step's time: simulated (lockstep) or wall (realtime)."""
        if self.cfg.mode == "lockstep":
            ns = int(round(self._k * self._step_ns))
        else:
            ns = time.time_ns()
        stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)

    def _publish_state(self) -> None:
        """Publish the current state (lockstep: /clock first). Caller holds the lock (realtime)."""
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
            self._expected_tag = command_tag(st.sec, st.nanosec)
        self._js_pub.publish(js)
        self._last_publish = time.monotonic()

    def _publish_markers(self) -> None:
        self._marker_pub.publish(self._markers.build(self._x, self._js.header.stamp))

    # -- stepping ------------------------------------------------------------------------------
    def _step(self, tau) -> bool:
        """One plant step from step k with command ``tau``; publishes k + 1. Returns False when the
        episode ended (diverged or duration reached)."""
        cfg = self.cfg
        cmd = self._tau_cmd
        cmd[0], cmd[1], cmd[2] = tau
        ok = plant_step(self._x, cmd, self._k * cfg.h, cfg.h, cfg.arm, cfg.torque_limit,
                        cfg.disturbance, cfg.max_velocity, self._x_next, self._tau_applied)
        if not ok:
            self._diverged()
            return False
        self._x, self._x_next = self._x_next, self._x
        self._k += 1
        self._publish_state()
        if self._markers is not None and self._k % cfg.marker_every == 0:
            self._publish_markers()
        if cfg.n_steps and self._k >= cfg.n_steps:
            self._state = DONE
            self.get_logger().info(f"episode finished: t = {self._k * cfg.h:g} s after {self._k} steps "
                                   f"(duration {cfg.duration:g} s); stepping stopped")
            if cfg.exit_on_done:
                self.finished = True
            return False
        return True

    def _diverged(self) -> None:
        cfg = self.cfg
        xn = self._x_next
        why = ("the new state is not finite" if not np.all(np.isfinite(xn)) else
               f"|joint velocity| {np.max(np.abs(xn[3:])):.4g} rad/s exceeds max_velocity = {cfg.max_velocity:g} rad/s")
        self._state = DIVERGED
        self.get_logger().error(
            f"episode diverged at t = {self._k * cfg.h:.6g} s (step {self._k} -> {self._k + 1}): {why}; "
            f"stepping stopped and the diverged state is not published. Call the reset_arm service to "
            f"start a new episode.")
        if cfg.exit_on_done:
            self.exit_code = 1
            self.finished = True

    def _realtime_loop(self) -> None:
        _set_timer_slack()
        if self.cfg.rt_priority > 0:
            try:  # pid 0 = this thread only; the executor and DDS threads keep normal scheduling
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.cfg.rt_priority))
                self.get_logger().info(f"step thread runs SCHED_FIFO priority {self.cfg.rt_priority}")
            except (AttributeError, OSError) as exc:
                self.get_logger().warning(f"could not switch the step thread to SCHED_FIFO priority "
                                          f"{self.cfg.rt_priority} ({exc}); it runs with normal scheduling, "
                                          f"expect more jitter on a loaded machine")
        period = self._period_ns
        max_lag = max(50 * period, 50_000_000)
        stats = self.stats
        stop = self._stop_event
        deadline = time.monotonic_ns() + period
        try:
            while not stop.is_set():
                sleep_until(deadline)
                now = time.monotonic_ns()
                with self._lock:
                    if self._state == RUNNING:
                        stats.record(now)
                        self._step(self._held)
                    else:
                        stats.break_chain()
                        if self._state == WAITING:  # the initial state, at the rate, until a command
                            self._publish_state()
                deadline += period
                if now - deadline > max_lag:  # far behind (suspended?): restart the schedule
                    self.resyncs += 1
                    deadline = now + period
        except Exception as exc:  # noqa: BLE001 - shutdown races: the context is gone
            if self.context.ok() and not stop.is_set():
                self.get_logger().error(f"step thread failed: {exc!r}")
                self.exit_code = 1
                self.finished = True

    # -- callbacks -----------------------------------------------------------------------------
    def _reject(self, why: str) -> None:
        self.rejected += 1
        hold = ("still waiting for a valid command for the current step" if self.cfg.mode == "lockstep"
                else "the last valid command holds")
        self.get_logger().warning(f"rejected torque command ({why}); {hold} "
                                  f"[{self.rejected} rejected so far]", throttle_duration_sec=1.0)

    def _on_command_realtime(self, msg) -> None:
        tau = check_command(msg.data)
        if type(tau) is str:
            self._reject(tau)
            return
        self._held = tau
        self.accepted += 1
        if self._state == WAITING:
            with self._lock:
                if self._state == WAITING:
                    self._state = RUNNING
                    self.get_logger().info("first command received: integrating")

    def _on_command_lockstep(self, msg) -> None:
        tau = check_command(msg.data)
        if type(tau) is str:
            self._reject(tau)
            return
        if self._state != WAITING:
            self.ignored += 1
            return
        dim = msg.layout.dim
        if dim:
            label = dim[0].label
            if label.startswith(TAG_PREFIX) and label != self._expected_tag:
                self.stale += 1
                return
        self.accepted += 1
        self.stats.record(time.monotonic_ns(), count_overruns=False)
        self._step(tau)

    def _lockstep_watchdog(self) -> None:
        if self._state == WAITING and time.monotonic() - self._last_publish >= self.cfg.lockstep_resend_s:
            self.resends += 1
            self.stats.overruns = self.resends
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
                self._state = WAITING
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
        window_s, rate, mean_ms, p99_ms, max_ms = self.stats.take_window()
        now = self.get_clock().now().to_msg()
        m = PlantTiming()
        m.stamp = now
        m.mode = self.cfg.mode
        m.steps = self.stats.steps_total
        m.window_s = window_s
        m.achieved_rate_hz = rate
        m.mean_period_ms, m.p99_period_ms, m.max_period_ms = mean_ms, p99_ms, max_ms
        m.overruns = self.stats.overruns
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
            "max_period_ms": f"{m.max_period_ms:.4f}", "overruns": m.overruns, "resyncs": self.resyncs,
            "accepted_commands": self.accepted, "rejected_commands": self.rejected,
            "stale_commands": self.stale, "ignored_commands": self.ignored, "resends": self.resends,
        }
        st.values = [KeyValue(key=k, value=str(v)) for k, v in kv.items()]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = now
        self._diag_pub.publish(arr)


# ----------------------------------------------------------------------------------------------
# main
# ----------------------------------------------------------------------------------------------

def main(args=None) -> int:
    stop = threading.Event()

    def on_signal(signum, frame):  # noqa: ARG001
        stop.set()

    # Our own handlers (not rclpy's): the loop below ends, then everything is torn down in order.
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node = None
    try:
        from rclpy.experimental import EventsExecutor
        from rclpy.signals import SignalHandlerOptions

        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as exc:  # noqa: BLE001 - e.g. malformed --ros-args
            print(f"plant: cannot initialize ROS: {exc}\n(hint: parameter arrays must have one type, "
                  f"e.g. initial_position:=[0.0,-0.7,-1.0])", file=sys.stderr)
            return 2
        node = PlantNode()
        try:
            cfg = node.configure()
        except ConfigError as exc:
            print(f"plant: {exc}", file=sys.stderr)
            return 2
        if cfg.mode == "realtime":
            sys.setswitchinterval(5e-4)  # bound the wait of the step thread for the GIL
        gc.collect()
        gc.freeze()  # start-up objects out of the collector's way (shorter gen-2 pauses)
        executor = EventsExecutor()
        executor.add_node(node)
        node.start()
        while not stop.is_set() and not node.finished and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        if node.finished and not stop.is_set():
            # let the last messages reach their subscribers before leaving
            end = time.monotonic() + 0.3
            while time.monotonic() < end and rclpy.ok():
                executor.spin_once(timeout_sec=0.05)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if stop.is_set():
            node.get_logger().info(f"shutting down on signal after {node.stats.steps_total} steps")
        node.stop()
        executor.remove_node(node)
        return node.exit_code
    except KeyboardInterrupt:  # pragma: no cover - a signal before our handlers were in place
        return 0
    finally:
        if node is not None:
            node.stop()
            try:
                node.destroy_node()
            except Exception:  # noqa: BLE001
                pass
        try:
            rclpy.try_shutdown()
        except Exception:  # noqa: BLE001
            pass


if __name__ == "__main__":
    sys.exit(main())
