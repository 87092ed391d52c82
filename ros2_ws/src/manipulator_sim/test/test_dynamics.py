"""Verification of manipulator_sim.dynamics against INDEPENDENT references.

* A symbolic Euler-Lagrange derivation written here with sympy (positions of the three point masses
  from eqs. 1-6, KE from eq. 9, PE with gravity along -y, L = KE - PE, eq. 13), from which D(q) and
  the bias h(q, qd) = P + R + G are extracted. It shares no code with dynamics.py and never uses
  the printed eqs. 15-35 (which carry typos, see shared/notes/paper-notes.md).
* Structural properties (D symmetric positive definite, dD/dt - 2C skew-symmetric) built from the
  implementation's own D and h in a way that can fail (see test_skew_symmetry_of_implementation).
* Conservation of energy, the 4th order of RK4, gravity compensation, and plant_step's conventions
  (saturation, disturbance window, divergence flag) against hand-computed values.
* Hand-computed forward kinematics / energy, and ArmParams validation messages.

The sympy derivation takes < 1 s and is cached per test session (functools.lru_cache).
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from manipulator_sim.dynamics import (
    NO_DISTURBANCE,
    ArmParams,
    ThreeLinkArm,
    plant_step,
)

N_RANDOM = 50  # random states / parameter sets per comparison


# ----------------------------------------------------------------------------------------------
# The independent symbolic model
# ----------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def symbolic_model():
    """Euler-Lagrange derivation of the arm; returns numpy functions of (q, qd, params).

    params = (m1, m2, m3, l1, l2, l3, g). Derived once per session.
    """
    import sympy as sp

    t = sp.symbols("t")
    m1, m2, m3, l1, l2, l3, g = par = sp.symbols("m1 m2 m3 l1 l2 l3 g", positive=True)
    th = [sp.Function(f"theta{i}")(t) for i in (1, 2, 3)]
    # eqs. 1-6: relative joint angles, point masses at the link ends
    a1, a2, a3 = th[0], th[0] + th[1], th[0] + th[1] + th[2]
    x1, y1 = l1 * sp.cos(a1), l1 * sp.sin(a1)
    x2, y2 = x1 + l2 * sp.cos(a2), y1 + l2 * sp.sin(a2)
    x3, y3 = x2 + l3 * sp.cos(a3), y2 + l3 * sp.sin(a3)
    pts = ((m1, x1, y1), (m2, x2, y2), (m3, x3, y3))
    # eq. 9 and the potential energy with gravity along -y (zero at y = 0)
    ke = sum(sp.Rational(1, 2) * m * (sp.diff(x, t) ** 2 + sp.diff(y, t) ** 2) for m, x, y in pts)
    pe = sum(m * g * y for m, _, y in pts)
    lag = ke - pe
    # eq. 13: d/dt dL/d(qd) - dL/dq = tau
    el = [sp.diff(sp.diff(lag, sp.diff(q, t)), t) - sp.diff(lag, q) for q in th]

    qs, ws, acs = sp.symbols("q1:4"), sp.symbols("w1:4"), sp.symbols("a1:4")
    # theta'' -> a, theta' -> w, theta -> q, highest derivative first (so that no inner one is hit)
    acc_sub = {sp.diff(th[i], t, 2): acs[i] for i in range(3)}
    vel_sub = {sp.diff(th[i], t): ws[i] for i in range(3)}
    pos_sub = {th[i]: qs[i] for i in range(3)}

    def plain(e):
        return sp.expand(e.subs(acc_sub).subs(vel_sub).subs(pos_sub))

    el = [plain(e) for e in el]
    D = sp.Matrix(3, 3, lambda i, j: sp.diff(el[i], acs[j]))
    h = sp.Matrix([e.subs({a: 0 for a in acs}) for e in el])
    G = h.subs({w: 0 for w in ws})
    # Christoffel-symbol Coriolis matrix of the SYMBOLIC D:
    # C_kj = sum_i 1/2 (dD_kj/dq_i + dD_ki/dq_j - dD_ij/dq_k) w_i
    C = sp.Matrix(3, 3, lambda k, j: sum(
        sp.Rational(1, 2) * (sp.diff(D[k, j], qs[i]) + sp.diff(D[k, i], qs[j])
                             - sp.diff(D[i, j], qs[k]))
        * ws[i] for i in range(3)))
    energy = plain(ke) + plain(pe)

    args = (qs, ws, par)
    f = {name: sp.lambdify(args, expr, "numpy") for name, expr in
         (("D", D), ("h", h), ("G", G), ("C", C), ("E", energy))}
    return {
        "D": lambda q, w, p: np.array(f["D"](q, w, p), dtype=float),
        "h": lambda q, w, p: np.array(f["h"](q, w, p), dtype=float).reshape(3),
        "G": lambda q, p: np.array(f["G"](q, (0.0, 0.0, 0.0), p), dtype=float).reshape(3),
        "C": lambda q, w, p: np.array(f["C"](q, w, p), dtype=float),
        # vectorised over rows of q, w (shape (n, 3)):
        "E": lambda q, w, p: np.asarray(f["E"](tuple(q.T), tuple(w.T), p), dtype=float),
    }


def random_params(rng) -> ArmParams:
    return ArmParams(masses=tuple(rng.uniform(0.05, 5.0, 3)),
                     lengths=tuple(rng.uniform(0.1, 2.0, 3)),
                     gravity=float(rng.uniform(0.5, 20.0)))


def ptuple(p: ArmParams):
    return (*p.masses, *p.lengths, p.gravity)


def random_cases(seed, n=N_RANDOM):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = random_params(rng)
        yield (p, rng.uniform(-math.pi, math.pi, 3), rng.uniform(-5.0, 5.0, 3),
               rng.uniform(-50, 50, 3))


def close(actual, expected, rel=1e-10):
    """|actual - expected| <= rel * max(1, |expected|_inf), elementwise."""
    expected = np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.max(np.abs(expected))))
    np.testing.assert_allclose(actual, expected, rtol=0, atol=rel * scale)


# ----------------------------------------------------------------------------------------------
# 1. Against the symbolic Euler-Lagrange model
# ----------------------------------------------------------------------------------------------

def test_mass_matrix_matches_symbolic_derivation():
    sym = symbolic_model()
    for p, q, w, _ in random_cases(1):
        close(ThreeLinkArm(p).mass_matrix(q), sym["D"](q, w, ptuple(p)))


def test_bias_matches_symbolic_derivation():
    """The implementation's h = P + R + G equals the Lagrangian's d/dt dL/dqd - dL/dq at qdd = 0.
    """
    sym = symbolic_model()
    for p, q, w, _ in random_cases(2):
        arm = ThreeLinkArm(p)
        close(arm.bias(q, w), sym["h"](q, w, ptuple(p)))
        close(arm.bias(q, np.zeros(3)), sym["G"](q, ptuple(p)))  # the gravity part alone


def test_forward_dynamics_matches_solving_symbolic_model():
    sym = symbolic_model()
    for p, q, w, tau in random_cases(3):
        expected = np.linalg.solve(sym["D"](q, w, ptuple(p)), tau - sym["h"](q, w, ptuple(p)))
        # D is ill-conditioned for some random parameter sets: compare the residual in torque units
        # and the accelerations with a tolerance scaled by the condition number.
        qdd = ThreeLinkArm(p).forward_dynamics(q, w, tau)
        D = sym["D"](q, w, ptuple(p))
        close(D @ qdd + sym["h"](q, w, ptuple(p)), tau)
        close(qdd, expected, rel=1e-12 * np.linalg.cond(D) + 1e-10)


def test_default_parameters_match_symbolic_derivation():
    sym = symbolic_model()
    p = ArmParams()
    arm = ThreeLinkArm(p)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, w = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        close(arm.mass_matrix(q), sym["D"](q, w, ptuple(p)))
        close(arm.bias(q, w), sym["h"](q, w, ptuple(p)))


# ----------------------------------------------------------------------------------------------
# 2. Structure: D SPD, dD/dt - 2C skew-symmetric
# ----------------------------------------------------------------------------------------------

def test_mass_matrix_symmetric_positive_definite():
    for p, q, _, _ in random_cases(5):
        D = ThreeLinkArm(p).mass_matrix(q)
        np.testing.assert_array_equal(D, D.T)
        eig = np.linalg.eigvalsh(D)
        assert eig.min() > 0.0, (p, q, eig)
        np.linalg.cholesky(D)  # raises if not positive definite


def _implementation_coriolis(arm, q, w):
    """The Coriolis matrix C(q, w) implied by the implementation's bias.

    h(q, w) - G(q) = V(w) is a quadratic form in w: V_k(w) = sum_ij Gamma_kij w_i w_j with Gamma
    symmetric in (i, j). Its symmetric bilinear form B(u, v) = (V(u + v) - V(u) - V(v)) / 2 is
    exact (no step size), and C(q, w)_kj = B_k(w, e_j) = sum_i Gamma_kij w_i is the
    Christoffel-form C, unique for a given V. So C is obtained from the implementation alone,
    without assuming its internal split into P and R.
    """
    g = arm.bias(q, np.zeros(3))

    def V(v):
        return arm.bias(q, v) - g

    vw = V(w)
    C = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        C[:, j] = 0.5 * (V(w + e) - vw - V(e))
    return C


def _ddot_fd(arm, q, w, eps=1e-6):
    """dD/dt = sum_i dD/dq_i w_i by a central difference of the implementation's D along w."""
    return (arm.mass_matrix(q + eps * w) - arm.mass_matrix(q - eps * w)) / (2.0 * eps)


def _skew_defect(ddot, C):
    N = ddot - 2.0 * C
    return np.max(np.abs(N + N.T)) / max(1.0, np.max(np.abs(ddot)), np.max(np.abs(C)))


def test_coriolis_of_implementation_equals_christoffel_symbols_of_symbolic_D():
    sym = symbolic_model()
    for p, q, w, _ in random_cases(6):
        close(_implementation_coriolis(ThreeLinkArm(p), q, w), sym["C"](q, w, ptuple(p)))


def test_skew_symmetry_of_implementation():
    """dD/dt - 2C is skew-symmetric, with BOTH D and C taken from the implementation.

    dD/dt comes from finite differences of the implementation's D; C from the implementation's bias
    (see _implementation_coriolis). The property holds iff C + C^T = dD/dt, i.e. iff the
    centrifugal and Coriolis terms (P + R) are exactly the Christoffel symbols of the implemented D
    -- so this is a genuine consistency check between mass_matrix and bias (a wrong coefficient in
    P or R, or a D that does not belong to them, breaks it; see
    test_skew_check_detects_inconsistency). The finite difference error is ~eps^2 ~ 1e-12, far
    below the tolerance 1e-7.
    """
    worst = 0.0
    for p, q, w, _ in random_cases(7):
        arm = ThreeLinkArm(p)
        worst = max(worst, _skew_defect(_ddot_fd(arm, q, w), _implementation_coriolis(arm, q, w)))
        # the scalar consequence: qd^T (dD/dt) qd = 2 qd^T (h - G)   (power balance)
        lhs = w @ _ddot_fd(arm, q, w) @ w
        rhs = 2.0 * w @ (arm.bias(q, w) - arm.bias(q, np.zeros(3)))
        assert abs(lhs - rhs) <= 1e-7 * max(1.0, abs(rhs))
    assert worst < 1e-7, worst


def test_skew_check_detects_inconsistency():
    """The check above is not vacuous: a 1 % error in one Coriolis row is caught."""
    p = ArmParams()
    arm = ThreeLinkArm(p)
    q, w = np.array([0.3, -0.7, -1.0]), np.array([0.5, -0.3, 0.8])
    C_bad = _implementation_coriolis(arm, q, w) * np.array([[1.0], [1.01], [1.0]])
    assert _skew_defect(_ddot_fd(arm, q, w), C_bad) > 1e-5


# ----------------------------------------------------------------------------------------------
# 3. Integration: energy, RK4 order, gravity compensation, plant_step
# ----------------------------------------------------------------------------------------------

PAPER_REST_STATES = [(0.0, -0.7, -1.0), (-0.15, -0.85, -1.15), (0.15, -0.55, -0.85)]
HIGH_ENERGY_STATE = (0.3, -0.7, -1.0, 0.5, -0.3, 0.8)


def simulate(arm, x0, h, T, tau=(0.0, 0.0, 0.0)):
    """States x_0..x_n of n = T/h steps of ThreeLinkArm.step with tau held; shape (n + 1, 6)."""
    n = int(round(T / h))
    X = np.empty((n + 1, 6))
    X[0] = x0
    tau = np.asarray(tau, dtype=float)
    for k in range(n):
        X[k + 1] = arm.step(X[k], tau, h)
    return X


def energy_scale(p: ArmParams) -> float:
    """The scale g * sum_i m_i r_i (r_i = distance of mass i from the base when stretched): half
    the range of the potential energy. Used to normalise the drift, because E itself depends on the
    arbitrary zero of the potential (E0 ~ -0.14 J from (0.15, -0.55, -0.85), which would inflate a
    drift/|E0|).
    """
    r = np.cumsum(p.lengths)
    return p.gravity * float(np.dot(p.masses, r))


def energy_drift(p, X):
    """max_t |E(t) - E(0)| using the SYMBOLIC energy (independent of ThreeLinkArm.energy)."""
    E = symbolic_model()["E"](X[:, :3], X[:, 3:], ptuple(p))
    return float(np.max(np.abs(E - E[0]))), float(E[0])


@pytest.mark.parametrize("q0", PAPER_REST_STATES)
def test_energy_conserved_from_paper_rest_states(q0):
    """With tau = 0, no friction, 10 s at h = 1 ms. Measured (default arm): max|dE| / energy_scale
    = 1.3e-7, 6.2e-9, 8.4e-8 (max|dE| / |E0| = 6.2e-7, 1.8e-8, 2.0e-6) for the three states.
    """
    p = ArmParams()
    X = simulate(ThreeLinkArm(p), [*q0, 0, 0, 0], 1e-3, 10.0)
    drift, e0 = energy_drift(p, X)
    print(f"\n[energy] q0={q0} h=1ms T=10s: E0={e0:.6f} J, max|dE|={drift:.3e} J, "
          f"/energy_scale={drift / energy_scale(p):.2e}, /|E0|={drift / abs(e0):.2e}")
    assert drift / energy_scale(p) < 1e-6, (drift, e0)
    assert np.ptp(X[:, 0]) > 0.1  # not vacuous: the arm really swings


def test_rk4_energy_drift_is_fourth_order_high_energy():
    """From a high-energy state the drift at 1 ms is 1.6e-6 |E0| (3.7e-7 J, 1.1e-7 energy_scale);
    halving h divides it by ~16 (measured 14.96).
    """
    p = ArmParams()
    arm = ThreeLinkArm(p)
    d1, e0 = energy_drift(p, simulate(arm, HIGH_ENERGY_STATE, 1e-3, 10.0))
    d2, _ = energy_drift(p, simulate(arm, HIGH_ENERGY_STATE, 5e-4, 10.0))
    print(f"\n[rk4 energy] x0={HIGH_ENERGY_STATE} T=10s: E0={e0:.6f} J; max|dE| = {d1:.3e} J at 1 "
          f"ms (/|E0|={d1 / abs(e0):.2e}, /energy_scale={d1 / energy_scale(p):.2e}), {d2:.3e} J "
          f"at 0.5 ms; ratio {d1 / d2:.2f}")
    assert d1 / energy_scale(p) < 1e-6
    assert 10.0 < d1 / d2 < 22.0, (d1, d2, d1 / d2)


def test_rk4_state_error_is_fourth_order():
    """Global state error after 1 s against a reference at h = 1/32 ms. Measured: 2.3e-6, 1.5e-7,
    9.1e-9 at h = 2, 1, 0.5 ms (ratios 15.98, 16.00). (Over 10 s this motion is chaotic and the
    error is no longer in the asymptotic regime at h >= 1 ms.)
    """
    arm = ThreeLinkArm(ArmParams())
    ref = simulate(arm, HIGH_ENERGY_STATE, 1e-3 / 32, 1.0)[-1]
    errs = [np.max(np.abs(simulate(arm, HIGH_ENERGY_STATE, h, 1.0)[-1] - ref))
            for h in (2e-3, 1e-3, 5e-4)]
    print(f"\n[rk4 state] x0={HIGH_ENERGY_STATE} T=1s, max|x - x_ref| at h = 2, 1, 0.5 ms: "
          + ", ".join(f"{e:.3e}" for e in errs) + "; ratios "
          + ", ".join(f"{a / b:.2f}" for a, b in zip(errs, errs[1:])))
    for a, b in zip(errs, errs[1:]):
        assert 10.0 < a / b < 22.0, errs


@pytest.mark.parametrize("q0", PAPER_REST_STATES + [(1.0, 0.5, -2.0)])
def test_gravity_compensation_holds_rest(q0):
    p = ArmParams(masses=(0.3, 0.2, 0.15), lengths=(0.8, 0.4, 0.2), gravity=9.81)
    arm = ThreeLinkArm(p)
    G = symbolic_model()["G"](np.array(q0), ptuple(p))  # independent gravity torque
    X = simulate(arm, [*q0, 0, 0, 0], 1e-3, 1.0, tau=G)
    assert np.max(np.abs(X[:, :3] - np.array(q0))) < 1e-9
    assert np.max(np.abs(X[:, 3:])) < 1e-9
    # not vacuous: without the compensation the arm falls
    X0 = simulate(arm, [*q0, 0, 0, 0], 1e-3, 0.1)
    assert np.max(np.abs(X0[-1, :3] - np.array(q0))) > 1e-3


def _plant(x, tau_cmd, t, dist=NO_DISTURBANCE, limit=200.0, max_velocity=100.0, h=1e-3, p=None):
    vec = ArmParams().as_array() if p is None else p.as_array()
    x_out, tau_applied = np.empty(6), np.empty(3)
    ok = plant_step(np.asarray(x, dtype=float), np.asarray(tau_cmd, dtype=float), float(t), h, vec,
                    limit, np.asarray(dist, dtype=float), max_velocity, x_out, tau_applied)
    return ok, x_out, tau_applied


X_REST = np.array([0.0, -0.7, -1.0, 0.0, 0.0, 0.0])


def test_plant_step_saturates_at_torque_limit():
    arm = ThreeLinkArm(ArmParams())
    ok, x_out, tau = _plant(X_REST, [250.0, -1e6, 37.5], 0.0)
    assert ok
    np.testing.assert_array_equal(tau, [200.0, -200.0, 37.5])
    np.testing.assert_allclose(x_out, arm.step(X_REST, [200.0, -200.0, 37.5]), rtol=0, atol=1e-15)
    ok, _, tau = _plant(X_REST, [6.0, -7.0, 4.999], 0.0, limit=5.0)
    np.testing.assert_array_equal(tau, [5.0, -5.0, 4.999])
    ok, _, tau = _plant(X_REST, [np.inf, -np.inf, 0.0], 0.0)
    np.testing.assert_array_equal(tau, [200.0, -200.0, 0.0])


@pytest.mark.parametrize("t", [0.0, 1.999, 2.0, 3.3, 5.0005, 6.0, 6.001, 9.999])
def test_plant_step_disturbance_window(t):
    """Applied torque tau = sat(cmd) + A sin(omega t) only for t0 <= t <= t1 (ends included),
    sampled at the step's start time and held over the step (the new state equals an RK4 step with
    that constant torque).
    """
    A, omega, t0, t1 = 2.0, 100.0, 2.0, 6.0
    dist = [A, omega, t0, t1]
    d = A * math.sin(omega * t) if t0 <= t <= t1 else 0.0
    cmd = np.array([1.0, -2.0, 30.0])
    ok, x_out, tau = _plant(X_REST, cmd, t, dist=dist, limit=5.0)
    assert ok
    expected = np.array([1.0 + d, -2.0 + d, 5.0 + d])  # the disturbance acts after saturation
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(x_out,
                               ThreeLinkArm(ArmParams()).step(X_REST, expected), rtol=0,
                               atol=1e-15)


def test_plant_step_no_disturbance_by_default():
    for t in (0.0, 2.0, 4.0, 6.0):
        _, _, tau = _plant(X_REST, [1.0, 2.0, 3.0], t)
        np.testing.assert_array_equal(tau, [1.0, 2.0, 3.0])
        _, _, tau = _plant(X_REST, [1.0, 2.0, 3.0], t, dist=[0.0, 100.0, 0.0, 10.0])
        np.testing.assert_array_equal(tau, [1.0, 2.0, 3.0])


def test_plant_step_divergence_flag():
    assert _plant(X_REST, [0, 0, 0], 0.0)[0] is True
    for bad in (np.nan, np.inf, -np.inf):
        x = X_REST.copy()
        x[4] = bad
        assert _plant(x, [0, 0, 0], 0.0)[0] is False
        x = X_REST.copy()
        x[1] = bad
        assert _plant(x, [0, 0, 0], 0.0)[0] is False
    assert _plant(X_REST, [np.nan, 0, 0], 0.0)[0] is False  # a NaN command poisons the state
    # over-velocity: |qd_j| > max_velocity after the step
    x = X_REST.copy()
    x[3] = 120.0
    assert _plant(x, [0, 0, 0], 0.0)[0] is False
    x[3] = -120.0
    assert _plant(x, [0, 0, 0], 0.0)[0] is False
    # falling from rest gains |qd| ~ 1e-2 rad/s in one step: above a 1e-3 bound, below a 1.0 bound
    assert _plant(X_REST, [0, 0, 0], 0.0, max_velocity=1e-3)[0] is False
    assert _plant(X_REST, [0, 0, 0], 0.0, max_velocity=1.0)[0] is True


# ----------------------------------------------------------------------------------------------
# 4. Forward kinematics and energy, hand-computed (eqs. 1-6)
# ----------------------------------------------------------------------------------------------

L1, L2, L3 = 0.8, 0.4, 0.2
FK_CASES = [
    ((0.0, 0.0, 0.0), [(L1, 0), (L1 + L2, 0), (L1 + L2 + L3, 0)]),
    ((math.pi / 2, 0.0, 0.0), [(0, L1), (0, L1 + L2), (0, L1 + L2 + L3)]),
    ((0.0, math.pi / 2, 0.0), [(L1, 0), (L1, L2), (L1, L2 + L3)]),
    ((math.pi / 2, -math.pi / 2, -math.pi / 2), [(0, L1), (L2, L1), (L2, L1 - L3)]),
    ((math.pi, math.pi, math.pi), [(-L1, 0), (-L1 + L2, 0), (-L1 + L2 - L3, 0)]),
    ((-math.pi / 2, 0.0, math.pi), [(0, -L1), (0, -L1 - L2), (0, -L1 - L2 + L3)]),
]


@pytest.mark.parametrize("q, expected", FK_CASES)
def test_forward_kinematics_hand_computed(q, expected):
    fk = ThreeLinkArm(ArmParams(lengths=(L1, L2, L3))).forward_kinematics(q)
    np.testing.assert_allclose(fk, np.array(expected, dtype=float), rtol=0, atol=1e-15)


def test_forward_kinematics_general_angle():
    q = (0.3, -0.7, -1.0)
    x1, y1 = L1 * math.cos(0.3), L1 * math.sin(0.3)
    x2, y2 = x1 + L2 * math.cos(-0.4), y1 + L2 * math.sin(-0.4)
    x3, y3 = x2 + L3 * math.cos(-1.4), y2 + L3 * math.sin(-1.4)
    fk = ThreeLinkArm(ArmParams(lengths=(L1, L2, L3))).forward_kinematics(q)
    np.testing.assert_allclose(fk, [[x1, y1], [x2, y2], [x3, y3]], rtol=0, atol=1e-15)


def test_energy_potential_zero_at_y0_and_hand_computed():
    m = (0.3, 0.2, 0.15)
    g = 9.81
    arm = ThreeLinkArm(ArmParams(masses=m, lengths=(L1, L2, L3), gravity=g))
    assert arm.energy([0, 0, 0], [0, 0, 0]) == pytest.approx(0.0, abs=1e-15)  # all masses on y = 0
    assert arm.energy([math.pi, 0, 0], [0, 0, 0]) == pytest.approx(0.0, abs=1e-14)
    up = g * (m[0] * L1 + m[1] * (L1 + L2) + m[2] * (L1 + L2 + L3))
    assert arm.energy([math.pi / 2, 0, 0], [0, 0, 0]) == pytest.approx(up, rel=1e-14)
    assert arm.energy([-math.pi / 2, 0, 0], [0, 0, 0]) == pytest.approx(-up, rel=1e-14)
    # rigid rotation about the base at rate w: KE = 1/2 w^2 sum m_i r_i^2
    w = 1.7
    ke = 0.5 * w * w * (m[0] * L1 ** 2 + m[1] * (L1 + L2) ** 2 + m[2] * (L1 + L2 + L3) ** 2)
    assert arm.energy([0, 0, 0], [w, 0, 0]) == pytest.approx(ke, rel=1e-14)


def test_energy_matches_symbolic():
    sym = symbolic_model()
    for p, q, w, _ in random_cases(8, n=20):
        e = sym["E"](q[None, :], w[None, :], ptuple(p))
        assert ThreeLinkArm(p).energy(q, w) == pytest.approx(float(np.ravel(e)[0]), rel=1e-12,
                                                             abs=1e-12)


# ----------------------------------------------------------------------------------------------
# 5. ArmParams validation
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, needle", [
    (dict(masses=(0.1, -0.1, 0.1)), "masses[1]"),
    (dict(masses=(0.0, 0.1, 0.1)), "masses[0]"),
    (dict(lengths=(0.8, 0.0, 0.2)), "lengths[1]"),
    (dict(lengths=(0.8, 0.4, -0.2)), "lengths[2]"),
    (dict(masses=(0.1, 0.1)), "masses"),
    (dict(lengths=(0.8, 0.4, 0.2, 0.1)), "lengths"),
    (dict(masses=(0.1, float("nan"), 0.1)), "masses[1]"),
    (dict(lengths=(float("inf"), 0.4, 0.2)), "lengths[0]"),
    (dict(gravity=float("nan")), "gravity"),
    (dict(gravity=-9.81), "gravity"),
    (dict(gravity="strong"), "gravity"),
    (dict(masses=None), "masses"),
    (dict(masses="abc"), "masses"),
])
def test_arm_params_invalid(kwargs, needle):
    with pytest.raises(ValueError) as exc:
        ArmParams(**kwargs)
    assert needle in str(exc.value)


def test_arm_params_defaults_and_array():
    p = ArmParams()
    assert p.masses == (0.1, 0.1, 0.1) and p.lengths == (0.8, 0.4, 0.2) and p.gravity == 9.81
    np.testing.assert_array_equal(p.as_array(), [0.1, 0.1, 0.1, 0.8, 0.4, 0.2, 9.81])
    assert ArmParams(gravity=0).gravity == 0.0  # zero gravity is allowed


def test_arm_params_from_yaml(tmp_path):
    f = tmp_path / "arm.yaml"
    f.write_text("masses: [1, 2, 3]\nlengths: [0.5, 0.5, 0.25]\ngravity: 1.62\n")
    p = ArmParams.from_yaml(f)
    assert p.masses == (1.0, 2.0, 3.0) and p.lengths == (0.5, 0.5, 0.25) and p.gravity == 1.62
    # top-level 'arm:' section, rest defaults
    f.write_text("arm:\n  masses: [1, 2, 3]\nother: 1\n")
    p = ArmParams.from_yaml(f)
    assert p.masses == (1.0, 2.0, 3.0) and p.lengths == ArmParams().lengths


def test_arm_params_builtin_yaml_matches_defaults():
    from importlib import resources

    with resources.as_file(resources.files("manipulator_sim").joinpath(
            "config/arm_default.yaml")) as f:
        assert ArmParams.from_yaml(f) == ArmParams()


@pytest.mark.parametrize("text, needles", [
    ("masses: [1, 2, 3]\nmass_scale: 2\n", ["unknown field", "mass_scale"]),
    ("masses: [1, 2]\n", ["masses", "3 values"]),
    ("lengths: [1, 0, 1]\n", ["lengths[1]"]),
    ("gravity: .nan\n", ["gravity"]),
    ("masses: [1, 2, 3\n", ["not valid YAML"]),
    ("- 1\n- 2\n", ["expected a mapping"]),
    ("", ["expected a mapping"]),
])
def test_arm_params_yaml_errors(tmp_path, text, needles):
    f = tmp_path / "bad_arm.yaml"
    f.write_text(text)
    with pytest.raises(ValueError) as exc:
        ArmParams.from_yaml(f)
    msg = str(exc.value)
    assert str(f) in msg  # names the file ...
    for n in needles:     # ... and the field / the problem
        assert n in msg, msg


def test_arm_params_missing_file(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ValueError, match="arm_params_file .*nope.yaml.* does not exist"):
        ArmParams.from_yaml(missing)


def test_with_payload_scale_multiplies_only_m3():
    p = ArmParams(masses=(0.3, 0.2, 0.15), lengths=(0.7, 0.5, 0.3), gravity=9.0)
    q = p.with_payload_scale(1.1)
    assert q.masses[:2] == p.masses[:2]
    assert q.masses[2] == pytest.approx(0.165, rel=1e-15)
    assert q.lengths == p.lengths and q.gravity == p.gravity
    assert p.masses == (0.3, 0.2, 0.15)  # the original is unchanged
    for bad in (0.0, -1.1, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="payload_scale"):
            p.with_payload_scale(bad)
