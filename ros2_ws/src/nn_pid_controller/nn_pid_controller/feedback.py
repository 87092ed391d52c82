"""Feedback linearization (paper section 3) and the one closed-loop control step.

With e = theta_r - theta, the computed-torque law on the controller's NOMINAL model

    tau = D(theta) (theta_r'' + V(e)) + P + R + G,      then saturated at +/- torque_limit

makes e'' = -V when the nominal model equals the plant (``shared/notes/paper-notes.md``: eqs. 85-87
as printed, u = theta_r'' - V, would give e'' = V, unstable for PID-like V; we use u = theta_r'' + V).

:func:`control_step` is the only implementation of "from a measured state to a torque command": the
controller node calls it once per JointState message and the batch engine calls it inside its
compiled loop, so both give the same numbers.
"""
from __future__ import annotations

from numba import njit

from manipulator_sim.dynamics import mass_and_bias, saturate

from .controllers import controller_step


@njit(cache=True)
def computed_torque(q, qd, qdd_ref, v, arm_nominal, torque_limit, tau_out):
    """tau = D(q)(qdd_ref + v) + P + R + G on the nominal model, saturated; into ``tau_out``."""
    d11, d12, d13, d22, d23, d33, h1, h2, h3 = mass_and_bias(q[0], q[1], q[2], qd[0], qd[1], qd[2],
                                                            arm_nominal)
    u1, u2, u3 = qdd_ref[0] + v[0], qdd_ref[1] + v[1], qdd_ref[2] + v[2]
    tau_out[0] = saturate(d11 * u1 + d12 * u2 + d13 * u3 + h1, torque_limit)
    tau_out[1] = saturate(d12 * u1 + d22 * u2 + d23 * u3 + h2, torque_limit)
    tau_out[2] = saturate(d13 * u1 + d23 * u2 + d33 * u3 + h3, torque_limit)


@njit(cache=True)
def control_step(cid, params, state, q, qd, q_ref, qdd_ref, h, arm_nominal, torque_limit,
                 e_out, v_out, tau_out):
    """One control period: e = q_ref - q, V = controller(e) (updates ``state`` in place), then the
    computed torque. Writes the error, V and the saturated torque into ``e_out``, ``v_out``,
    ``tau_out``.

    ``params`` and ``state`` are the (3, P_MAX) and (3, S_MAX) arrays of
    :func:`nn_pid_controller.controllers.controller_step`.
    """
    for j in range(3):
        e_out[j] = q_ref[j] - q[j]
    controller_step(cid, params, state, e_out, h, v_out)
    computed_torque(q, qd, qdd_ref, v_out, arm_nominal, torque_limit, tau_out)
