"""The controller node's core (no rclpy) on realtime sampling: a state it could not answer (missed)
does not change the loop's gains: the step uses the true sample interval.
"""
from __future__ import annotations

import numpy as np

from nn_pid_controller.core import MAX_GAP_STEPS, ControllerCore
from nn_pid_controller.gains import default_gains_path, gains_parameter_names, get_spec

Q0, QD = np.array([0.1, -0.6, -0.9]), np.zeros(3)
Q2 = Q0 + np.array([2e-3, -1e-3, 3e-3])


def pd_core(rate_hz):
    """The pid with i = 0 (the integral's first sample depends on h), p and d of the example."""
    core = ControllerCore("pid", str(default_gains_path("pid")), rate_hz=rate_hz)
    names = gains_parameter_names(get_spec("pid"))
    core.set_gains({n: 0.0 for n in names if n.endswith(".i")})
    return core


def test_a_missed_state_is_a_longer_sample_not_a_faster_error():
    """States at 0 and 2 ms to a 1 kHz core (the 1 ms state missed) give the command of a 500 Hz
    core that got the same two states: d (e(2 ms) - e(0)) / 2 ms, not / 1 ms.
    """
    fast, slow = pd_core(1000.0), pd_core(500.0)
    for core in (fast, slow):
        core.step(0, Q0, QD)
        core.step(2_000_000, Q2, QD)
    assert fast.missed == 1
    np.testing.assert_allclose(fast.tau, slow.tau, rtol=1e-12, atol=1e-12)
    # and it differs from what a dt = h step would give (the derivative read at twice the rate)
    naive = pd_core(1000.0)
    naive.step(0, Q0, QD)
    naive.step(1_000_000, Q2, QD)
    assert np.max(np.abs(naive.tau - fast.tau)) > 1e-3


def test_consecutive_states_use_one_period_and_long_gaps_are_capped():
    a, b = pd_core(1000.0), pd_core(1000.0)
    for k in range(5):
        a.step(k * 1_000_000, Q0 + 1e-3 * k, QD)
    assert a.missed == 0
    b.step(0, Q0, QD)
    b.step(5_000_000_000, Q2, QD)        # 5 s without a state (a paused plant): capped
    assert b.missed == MAX_GAP_STEPS - 1
