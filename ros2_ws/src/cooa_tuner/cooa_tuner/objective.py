"""The objective of the tuning (paper eq. 133), accumulated step by step.

    ITSE = sum_k t_k sum_j e_j(k)^2 h,    C0 = slope sign changes of the three torque commands,
    J = ITSE + rho C0,   rho = 1e-8

:func:`objective_update` is its only implementation: the batch engine's kernel and the graph backend of
``evaluate`` (which computes the objective from the controller's published messages) both call it.
"""
from __future__ import annotations

from numba import njit

#: The weight of the sign-change count in the objective (eq. 133).
RHO = 1e-8


@njit(cache=True)
def objective_update(k, t, h, e, tau, acc, emax, prev_tau, last_sign):
    """Accumulate step k of the objective (eq. 133) in place and return the number of new slope sign
    changes. ``acc`` (3,) collects t e_j^2 h per joint (ITSE), ``emax`` (3,) max |e_j|, ``prev_tau`` the
    previous torque command, ``last_sign`` the sign of each torque's last non-zero slope (0 = none yet).
    A slope sign change is counted when a torque's slope changes sign between two non-zero slopes
    (flat stretches, e.g. while saturated, are skipped). The engine's kernel and the graph backend of
    ``evaluate`` both call this function."""
    c0 = 0
    for j in range(3):
        ej = e[j]
        acc[j] += t * ej * ej * h
        a = abs(ej)
        if a > emax[j]:
            emax[j] = a
        if k > 0:
            slope = tau[j] - prev_tau[j]
            if slope != 0.0:
                sgn = 1.0 if slope > 0.0 else -1.0
                if last_sign[j] != 0.0 and sgn != last_sign[j]:
                    c0 += 1
                last_sign[j] = sgn
        prev_tau[j] = tau[j]
    return c0


def objective_definition(controller: str, scenarios, arm_nominal, rho: float, derivative_start: str) -> dict:
    """Everything that defines the cost of a candidate, fully resolved and JSON-able: the controller,
    each scenario's full definition (trajectory included), the controller's nominal arm, rho and the
    derivative-start convention."""
    arm = arm_nominal.as_array() if hasattr(arm_nominal, "as_array") else arm_nominal
    return {"controller": str(controller),
            "scenarios": {s.name: s.to_dict() for s in scenarios},
            "arm_nominal": [float(v) for v in arm],
            "rho": float(rho),
            "derivative_start": str(derivative_start)}


def objective_digest(definition: dict) -> str:
    """sha256 of a canonical JSON form of :func:`objective_definition` (floats by repr, so equal
    definitions give equal digests on every host)."""
    import hashlib
    import json

    return hashlib.sha256(json.dumps(definition, sort_keys=True, separators=(",", ":")).encode()).hexdigest()
