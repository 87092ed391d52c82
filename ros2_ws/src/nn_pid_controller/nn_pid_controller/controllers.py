"""The controller registry: names, parameter vectors, state sizes, and the compiled step.

Every controller acts per joint n = 1..3 with its own parameter set (``shared/notes/paper-notes.md``).
A controller is described by a :class:`ControllerSpec`; its step is written once, for lane l of a lane
of episodes (``networks`` module docstring, "Lanes"):

    v = step_lane(p, s, l, e, h)    # p[i, l]: parameter i, s[i, l]: state entry i (updated in place)

:func:`controller_lanes` dispatches on the integer id and loops that step over the lanes for all three
joints; it is the only implementation: the batch engine calls it inside its compiled loop with lanes
of W episodes, the controller node (through :func:`controller_step` and
``feedback.control_step``) with a lane of one. Parameters and state travel as (3, P_MAX[, W]) and
(3, S_MAX[, W]) float64 arrays (rows = joints; unused trailing entries are ignored), so one compiled
kernel serves every controller.

The flat parameter vector that COOA tunes is joint-major: ``[joint1 params..., joint2 ..., joint3 ...]``
with names ``joint1.kp`` etc. (:meth:`ControllerSpec.full_names`). The search bounds of every
controller are in :mod:`nn_pid_controller.bounds`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import networks

from manipulator_sim.topics import JOINT_NAMES as JOINTS

# ----------------------------------------------------------------------------------------------
# Baseline: PID on the feedback-linearized loop, as a practitioner would (control_toolbox style):
# V = p e + i_term + d de/dt, i_term = i * integral(e) clamped to +/- i_clamp (anti-windup by
# clamping: the integral stops growing while clamped), de/dt by backward difference; the error before
# the start follows derivative_start as for every controller (networks.py, "Initial conditions").
# ----------------------------------------------------------------------------------------------
PID_PARAMS = ("p", "i", "d", "i_clamp")
PID_STATE = 3  # integral, previous error, started flag

#: Conventions for the error history before the first step (see networks.py, "Initial conditions"):
#: ``first_error`` -- e(-1) = e(0), no derivative kick (the default, for every controller); ``zero`` --
#: e(-1) = 0, the paper's literal zero initial conditions (a derivative kick of e(0)/h).
DERIVATIVE_START = ("first_error", "zero")
DEFAULT_DERIVATIVE_START = "first_error"


def check_derivative_start(value: str) -> str:
    if value not in DERIVATIVE_START:
        raise ValueError(f"'derivative_start' must be one of {', '.join(DERIVATIVE_START)}, got {value!r}")
    return value


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def pid_lane(p, s, l, e, h):
    """V = p e + clamp(i * integral) + d (e - e_prev) / h for lane l (one joint of one episode; the
    ``networks`` convention: ``p[i, l]``, ``s[i, l]``); state = [integral, previous error, started
    flag]. Branch-free (vectorizes over lanes, runs on NumPy arrays without numba too)."""
    kp, ki, kd, i_clamp = p[0, l], p[1, l], p[2, l], p[3, l]
    first = 1.0 - s[2, l]                   # 1.0 on the first step with derivative_start = first_error
    e_prev = s[1, l] + first * (e - s[1, l])
    integral = s[0, l] + h * e
    i_raw = ki * integral
    i_term = np.minimum(np.maximum(i_raw, -i_clamp), i_clamp)
    clamped = np.abs(i_raw) > i_clamp       # anti-windup: the integral does not grow while clamped
    s[0, l] = integral - clamped * (h * e)
    s[1, l] = e
    s[2, l] = 1.0
    return kp * e + i_term + kd * (e - e_prev) / h


@njit(cache=True, error_model="numpy")
def pid_step(p, s, e, h):
    """:func:`pid_lane` for one joint: ``p`` (4,) and ``s`` (3,) contiguous 1-D arrays (``s`` is
    updated in place); returns V."""
    return pid_lane(p.reshape((p.size, 1)), s.reshape((s.size, 1)), 0, e, h)


# ----------------------------------------------------------------------------------------------
# Registry
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ControllerSpec:
    """A controller: its name, integer id, per-joint parameter names, state size."""

    name: str
    cid: int
    param_names: tuple
    n_state: int
    equations: str
    description: str

    @property
    def n_params(self) -> int:
        """Parameters per joint."""
        return len(self.param_names)

    @property
    def dim(self) -> int:
        """Length of the flat parameter vector (all three joints)."""
        return 3 * self.n_params

    def full_names(self) -> list:
        return [f"{j}.{n}" for j in JOINTS for n in self.param_names]

    def pack(self, x) -> np.ndarray:
        """Flat parameter vector (dim,) -> the (3, P_MAX) array the compiled step takes."""
        x = check_vector(self, x)
        out = np.zeros((3, P_MAX))
        out[:, : self.n_params] = x.reshape(3, self.n_params)
        return out

    def init_state(self, derivative_start: str = DEFAULT_DERIVATIVE_START) -> np.ndarray:
        """The (3, S_MAX) initial state: zeros (the networks start at rest), and the ``started`` flag
        (the last state entry) 0 for ``first_error``, 1 for ``zero`` (see :data:`DERIVATIVE_START`)."""
        s = np.zeros((3, S_MAX))
        s[:, self.n_state - 1] = 0.0 if check_derivative_start(derivative_start) == "first_error" else 1.0
        return s


def check_vector(spec: ControllerSpec, x) -> np.ndarray:
    """Validate a flat parameter vector: right length, finite. Returns it as float64."""
    try:
        a = np.asarray(x, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"parameters of '{spec.name}' must be numbers") from None
    if a.size != spec.dim:
        raise ValueError(f"controller '{spec.name}' takes {spec.dim} parameters "
                         f"({spec.n_params} per joint x 3), got {a.size}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        names = spec.full_names()
        raise ValueError(f"parameters of '{spec.name}' must be finite: "
                         + ", ".join(f"{names[i]}={a[i]}" for i in bad[:5]))
    return a


CONTROLLERS = {
    "pid": ControllerSpec("pid", 0, PID_PARAMS, PID_STATE, "eq. 88 (baseline)",
                          "PID on the feedback-linearized loop with integral clamp (anti-windup)"),
    "nn_pipd": ControllerSpec("nn_pipd", 1, networks.NN_PIPD_PARAMS,
                              networks.NN_PIPD_STATE, "eqs. 89-98",
                              "Neural controller like PIPD (recurrent 4-node layer, paired layer, incremental output)"),
    "nn_pid": ControllerSpec("nn_pid", 2, networks.NN_PID_PARAMS,
                             networks.NN_PID_STATE, "eqs. 99-112",
                             "Neural network + PID with N/(s+N) filtered derivative"),
    "elnn_pid": ControllerSpec("elnn_pid", 3, networks.ELNN_PID_PARAMS,
                               networks.ELNN_PID_STATE, "eqs. 113-122",
                               "Elman neural network like PID (context layers with self-feedback)"),
}

P_MAX = max(s.n_params for s in CONTROLLERS.values())
S_MAX = max(s.n_state for s in CONTROLLERS.values())


def get_spec(name: str) -> ControllerSpec:
    """The spec of a controller by name; an unknown name raises ``ValueError`` listing the known ones."""
    try:
        return CONTROLLERS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown controller '{name}' (known: {', '.join(CONTROLLERS)})") from None


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def controller_lanes(cid, params, state, e, h, v_out):
    """V for all three joints of a lane of episodes of controller ``cid`` (0 pid, 1 nn_pipd,
    2 nn_pid, 3 elnn_pid): ``params`` (3, P_MAX, W), ``state`` (3, S_MAX, W) (updated in place),
    ``e`` and ``v_out`` (3, W). The dispatch is outside the loops; the loop over the W lanes is
    innermost and calls the controller's ``*_lane`` step (vectorized by LLVM)."""
    for j in range(3):
        p = params[j]
        s = state[j]
        if cid == 0:
            for l in range(e.shape[1]):
                v_out[j, l] = pid_lane(p, s, l, e[j, l], h)
        elif cid == 1:
            for l in range(e.shape[1]):
                v_out[j, l] = networks.nn_pipd_lane(p, s, l, e[j, l], h)
        elif cid == 2:
            for l in range(e.shape[1]):
                v_out[j, l] = networks.nn_pid_lane(p, s, l, e[j, l], h)
        else:
            for l in range(e.shape[1]):
                v_out[j, l] = networks.elnn_pid_lane(p, s, l, e[j, l], h)


@njit(cache=True, error_model="numpy")
def controller_step(cid, params, state, e, h, v_out):
    """V for all three joints of controller ``cid`` for one episode: :func:`controller_lanes` with a
    lane of one. ``params`` (3, P_MAX) and ``state`` (3, S_MAX) contiguous (``state`` is updated in
    place), ``e`` and ``v_out`` (3,)."""
    el = np.empty((3, 1))
    vl = np.empty((3, 1))
    for j in range(3):
        el[j, 0] = e[j]
    controller_lanes(cid, params.reshape((3, params.shape[1], 1)), state.reshape((3, state.shape[1], 1)),
                     el, h, vl)
    for j in range(3):
        v_out[j] = vl[j, 0]
