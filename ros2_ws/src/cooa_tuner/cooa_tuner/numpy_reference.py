"""The plain-NumPy reference of the engine's loop, for the benchmark and a cross-check test.

Run with ``NUMBA_DISABLE_JIT=1``: every ``@njit`` function of the model and the controllers is then
ordinary Python, and because those functions use only arithmetic and NumPy ufuncs, passing arrays
with one entry per episode runs the same source vectorized over all episodes (one Python-level step
loop, NumPy inside). Nothing here re-implements the equations: it calls ``control_step``,
``disturbance_torque``, ``saturate`` and ``rk4_step``; only the ITSE sum is written out (one line).

Limits (enough for the benchmark's training pair): every scenario of the batch must have the same
disturbance and torque limit; divergence is not tracked.
"""
from __future__ import annotations

import os

import numpy as np

from manipulator_sim.dynamics import disturbance_torque, rk4_step, saturate
from nn_pid_controller.feedback import control_step


def run_batch_numpy(engine, X, n_steps=None):
    """ITSE per (candidate, scenario) of the rows of X over the first ``n_steps`` steps."""
    if os.environ.get("NUMBA_DISABLE_JIT") != "1":
        raise RuntimeError("run_batch_numpy needs NUMBA_DISABLE_JIT=1 (it runs the njit sources as NumPy)")
    if len({tuple(d) for d in engine.dist}) != 1 or len(set(engine.torque_limit)) != 1:
        raise ValueError("the NumPy reference needs one disturbance and one torque limit for all scenarios")
    P = engine._pack(X)                                  # (N, 3, P_MAX)
    N, M = P.shape[0], len(engine.scenarios)
    E = N * M
    scen = np.tile(np.arange(M), N)
    params = np.repeat(P, M, axis=0).transpose(1, 2, 0).copy()   # (3, P_MAX, E)
    state = np.repeat(engine.state0[:, :, None], E, axis=2)  # (3, S_MAX, E)
    x = engine.x0[scen].T.copy()                          # (6, E)
    xn = np.empty_like(x)
    arm_plant = engine.arm_plant[scen].T.copy()           # (7, E)
    dist = engine.dist[0]
    limit = float(engine.torque_limit[0])
    h = engine.h
    T = int(n_steps or engine.n_steps.min())
    e, v, tau = np.empty((3, E)), np.empty((3, E)), np.empty((3, E))
    tau_app = np.empty((3, E))
    itse = np.zeros(E)
    for k in range(T):
        t = k * h
        control_step(engine.spec.cid, params, state, x[:3], x[3:], engine.q_ref[scen, k].T,
                     engine.qdd_ref[scen, k].T, h, engine.arm_nom_vec, limit, e, v, tau)
        itse += t * (e * e).sum(axis=0) * h
        d = disturbance_torque(t, dist)
        for j in range(3):
            tau_app[j] = saturate(tau[j], limit) + d
        rk4_step(x, tau_app, arm_plant, h, xn)
        x, xn = xn, x
    return itse.reshape(N, M)
