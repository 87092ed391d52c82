"""Candidate sets for the benchmarks: the controller's packaged default gains, jittered by +/-1 %
(deterministic), so the timed episodes run the full 10 s instead of diverging early.
"""
import numpy as np

from nn_pid_controller.gains import default_gains_path, load_gains


def candidates(spec, n, seed=0):
    x = load_gains(default_gains_path(spec.name)).vector
    rng = np.random.default_rng(seed)
    return x[None, :] * rng.uniform(0.99, 1.01, size=(n, x.size))
