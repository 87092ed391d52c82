"""Time-response metrics of a tracking episode (the columns of the paper's Table 4).

The paper reports rise time, maximum overshoot and settling time for a *tracking* task without
defining them; :func:`joint_response` applies the step-response definitions to one joint's tracking
error e(t) = theta_r(t) - theta(t) (its docstring gives our reading), :func:`time_response` to the
three joints of an episode. Undefined values are NaN.
"""
from __future__ import annotations

import numpy as np


def _first(mask):
    idx = np.flatnonzero(mask)
    return int(idx[0]) if idx.size else -1


def joint_response(t, e, band=0.02):
    """(rise_time, overshoot_percent, settling_time) of one joint's error ``e`` at times ``t``.

    For a moving reference the step-response definitions need a reading. We apply them to the
    tracking error e(t) = theta_r(t) - theta(t), which starts at the initial offset e0 = e(0) and
    should decay to zero:

    * rise time: from the first time |e| <= 0.9 |e0| to the first time |e| <= 0.1 |e0| (the
      response covers 10 % to 90 % of the initial offset);
    * overshoot: the largest excursion of e past zero, on the side opposite to e0, in percent of
      |e0| (0 when the error never changes sign);
    * settling time: the first time after which |e| stays within ``band`` (2 %) of |e0|.

    Where e0 = 0 (the episode starts on the reference) all three are undefined and reported as NaN;
    where a threshold is never reached the value is NaN as well. Every value is computed from the
    recorded error, at the 1 ms resolution of the simulation.
    """
    t, e = np.asarray(t, float), np.asarray(e, float)
    e0 = e[0]
    if not np.isfinite(e0) or abs(e0) < 1e-9 or not np.all(np.isfinite(e)):
        return np.nan, np.nan, np.nan
    a = np.abs(e)
    i10, i90 = _first(a <= 0.9 * abs(e0)), _first(a <= 0.1 * abs(e0))
    rise = t[i90] - t[i10] if i10 >= 0 and i90 >= 0 else np.nan
    opposite = -np.sign(e0) * e
    overshoot = max(0.0, float(opposite.max())) / abs(e0) * 100.0
    outside = np.flatnonzero(a > band * abs(e0))
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == len(e) - 1:
        settling = np.nan
    else:
        settling = float(t[outside[-1] + 1])
    return float(rise), float(overshoot), float(settling)


def time_response(t, error):
    """Per-joint rise time (s), overshoot (%) and 2 % settling time (s) of an (n, 3) error record;
    returns three arrays of shape (3,).
    """
    error = np.asarray(error, float)
    out = np.array([joint_response(t, error[:, j]) for j in range(error.shape[1])])
    return out[:, 0], out[:, 1], out[:, 2]
