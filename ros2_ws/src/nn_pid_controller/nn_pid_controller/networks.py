"""STUB (to be replaced): the paper's three NN-enhanced PID controllers (eqs. 89-122).

Interface contract (used by controllers.py): for each controller a tuple of per-joint parameter
names, a dict of default bounds {name: (lo, hi)}, a state size, and an njit step(p, s, e, h) -> v
that reads this joint's parameters p[0:n_params], updates this joint's state s[0:n_state] in place
and returns V for this joint.
"""
from numba import njit

NN_PIPD_PARAMS = ("kp1", "ki", "kp2", "kd")
NN_PIPD_BOUNDS = {n: (0.0, 1.0) for n in NN_PIPD_PARAMS}
NN_PIPD_STATE = 1
NN_PID_PARAMS = ("kp", "ki", "kd", "n")
NN_PID_BOUNDS = {n: (0.0, 1.0) for n in NN_PID_PARAMS}
NN_PID_STATE = 1
ELNN_PID_PARAMS = ("kp", "ki", "kd")
ELNN_PID_BOUNDS = {n: (0.0, 1.0) for n in ELNN_PID_PARAMS}
ELNN_PID_STATE = 1


@njit(cache=True)
def nn_pipd_step(p, s, e, h):
    return 0.0


@njit(cache=True)
def nn_pid_step(p, s, e, h):
    return 0.0


@njit(cache=True)
def elnn_pid_step(p, s, e, h):
    return 0.0
