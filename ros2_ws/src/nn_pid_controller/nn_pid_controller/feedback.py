"""Feedback linearization (paper section 3) and the one closed-loop control step.

:func:`computed_torque` is the computed-torque law on the controller's nominal model, saturated,
which makes e'' = -V (e = theta_r - theta; the sign: ``docs/controllers.md``, section 1).
:func:`control_step_lanes` is the only implementation of "from a measured state to a torque
command", over a lane of episodes of one scenario (the batch engine); :func:`control_step` is the
same with a lane of one (the controller node), so both give the same numbers.
"""
from __future__ import annotations

import functools

import numpy as np
from numba import njit

from manipulator_sim.dynamics import arm_tuple, mass_and_bias, saturate

from .controllers import N_BUILTIN, ControllerSpec, controller_lanes, kernel_dispatch, rebind


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def computed_torque(q1, q2, q3, w1, w2, w3, u1, u2, u3, arm_nominal, torque_limit):
    """The torque tau = D(q) u + P + R + G on the nominal model, u = theta_r'' + V, saturated
    (3-tuple).
    """
    d11, d12, d13, d22, d23, d33, h1, h2, h3 = mass_and_bias(q1, q2, q3, w1, w2, w3, arm_nominal)
    return (saturate(d11 * u1 + d12 * u2 + d13 * u3 + h1, torque_limit),
            saturate(d12 * u1 + d22 * u2 + d23 * u3 + h2, torque_limit),
            saturate(d13 * u1 + d23 * u2 + d33 * u3 + h3, torque_limit))


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def control_step_lanes(cid, params, state, x, q_ref, qdd_ref, h, arm_nominal, torque_limit,
                       e_out, v_out, tau_out):
    """One control period for a lane of W episodes of one scenario: e = q_ref - q, V =
    controller(e) (updates ``state`` in place), then the computed torque.

    ``x`` (6, W): the measured states [q; qd]; ``params`` (3, P_MAX, W), ``state`` (3, S_MAX, W)
    (:func:`nn_pid_controller.controllers.controller_lanes`); ``q_ref``, ``qdd_ref`` (3,): the
    reference of this step (shared by the lanes); writes the error, V and the saturated torque into
    ``e_out``, ``v_out``, ``tau_out`` (3, W).
    """
    r1, r2, r3 = q_ref[0], q_ref[1], q_ref[2]
    for l in range(x.shape[1]):
        e_out[0, l] = r1 - x[0, l]
        e_out[1, l] = r2 - x[1, l]
        e_out[2, l] = r3 - x[2, l]
    controller_lanes(cid, params, state, e_out, h, v_out)
    a = arm_tuple(arm_nominal)
    a1, a2, a3 = qdd_ref[0], qdd_ref[1], qdd_ref[2]
    for l in range(x.shape[1]):
        t1, t2, t3 = computed_torque(x[0, l], x[1, l], x[2, l], x[3, l], x[4, l], x[5, l],
                                     a1 + v_out[0, l], a2 + v_out[1, l], a3 + v_out[2, l],
                                     a, torque_limit)
        tau_out[0, l] = t1
        tau_out[1, l] = t2
        tau_out[2, l] = t3


@njit(cache=True, error_model="numpy")
def control_step(cid, params, state, q, qd, q_ref, qdd_ref, h, arm_nominal, torque_limit,
                 e_out, v_out, tau_out):
    """One control period of one episode (what the controller node calls):
    :func:`control_step_lanes` with a lane of one. Writes the error, V and the saturated torque
    into ``e_out``, ``v_out``, ``tau_out`` (3,).

    ``params`` and ``state`` are the contiguous (3, P_MAX) and (3, S_MAX) arrays of
    :meth:`nn_pid_controller.controllers.ControllerSpec.pack` / ``init_state``
    (``state`` is updated in place).
    """
    x = np.empty((6, 1))
    e = np.empty((3, 1))
    v = np.empty((3, 1))
    tau = np.empty((3, 1))
    for j in range(3):
        x[j, 0] = q[j]
        x[3 + j, 0] = qd[j]
    control_step_lanes(cid, params.reshape((3, params.shape[1], 1)),
                       state.reshape((3, state.shape[1], 1)),
                       x, q_ref, qdd_ref, h, arm_nominal, torque_limit, e, v, tau)
    for j in range(3):
        e_out[j] = e[j, 0]
        v_out[j] = v[j, 0]
        tau_out[j] = tau[j, 0]


@functools.lru_cache(maxsize=None)
def control_kernels(spec: ControllerSpec):
    """``(control_step_lanes, control_step)`` for ``spec``: the cached kernels of the built-in
    controllers, or kernels compiled for an extension's dispatch.
    """
    if spec.cid < N_BUILTIN:
        return control_step_lanes, control_step
    lanes = rebind(control_step_lanes, controller_lanes=kernel_dispatch(spec))
    return lanes, rebind(control_step, control_step_lanes=lanes)
