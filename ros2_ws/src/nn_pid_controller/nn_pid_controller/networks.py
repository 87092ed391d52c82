"""The paper's three NN-enhanced PID controllers (section 4, eqs. 89-122), per joint, in discrete time.

Interface contract (used by :mod:`nn_pid_controller.controllers`): for each controller a tuple of
per-joint parameter names ``*_PARAMS``, a state size ``*_STATE`` and an njit ``*_step(p, s, e, h) -> v``
that reads this joint's parameters ``p[0:n_params]``, updates this joint's state ``s[0:n_state]`` in place and returns V for this joint.
Each joint n = 1..3 has its own parameter set and its own state (``shared/notes/paper-notes.md``).
A step allocates nothing and never raises; a non-finite input or parameter gives a non-finite V
(the batch engine then marks the episode diverged).

Closed loop (section 3, with the sign of ``shared/notes/paper-notes.md``): the computed torque on the
nominal model makes every joint a double integrator ``e'' = -V`` (e = theta_r - theta), sampled at
h = 1 ms. The search bounds are in :mod:`nn_pid_controller.bounds`.

Initial conditions: zero for every network state and accumulator (O(-1), C(-1), N(-1), T(-1), the
integral sums), as the paper's equations imply. The error history before the start (e(-1), e(-2) and
NN+PID's filter state f(-1)) follows ONE convention for all four controllers, selected by
``derivative_start`` (:data:`nn_pid_controller.controllers.DERIVATIVE_START`):

* ``first_error`` (the default): the error before the start equals the first error, e(-1) = e(-2) =
  f(-1) = e(0), so the first derivative sample is 0 -- no "derivative kick", as a practitioner's PID
  (and ros2_controllers' ``pid_controller``) starts; the kick's size would be e(0)/h, an artefact of
  the sampling step, not of the structure;
* ``zero``: the paper's literal zero initial conditions, e(-1) = e(-2) = f(-1) = 0, so the first
  derivative sample is e(0)/h (in NN-PIPD and ELNN-PID it goes through a saturating activation, in
  NN+PID through the N/(s+N) filter).

Each step reads the history through ``first = 1 - started`` (the last state entry is the ``started``
flag): ``e_prev = s_prev + first (e - s_prev)``, branch-free; :meth:`ControllerSpec.init_state` sets
the flag to 0 for ``first_error`` (the first step substitutes e(0)) and to 1 for ``zero``.

Activations: H(x) = 4/(1+e^-x) - 2 (eq. 95) and H(x) = 2/(1+e^-x) - 1 (eqs. 103, 119), as printed,
with the argument of exp clamped: for x < -700 the value is the saturation level to double precision
(e^700 ~ 1e304), so e^-x can never overflow (the guard); NaN passes the clamp and propagates. (The
identical forms 2 tanh(x/2), tanh(x/2) cost twice as much in numba.)

NN-PIPD (eqs. 89-98), 40 parameters per joint
----------------------------------------------
    P1 = kp1 e(k)   I = ki sum_{j<=k} h e(j)   P2 = kp2 e(k)   D = kd (e(k) - e(k-1)) / h
    N1_1 = v11 P1 + v12 I      N1_2 = v21 P1 + v22 I      (eq. 93: block-diagonal feed-forward;
    N1_3 = v33 P2 + v34 D      N1_4 = v43 P2 + v44 D       its input vector prints P2 twice)
    O1_1 = H(N1_1) + v13 O1_1(k-1) + v31 O2_1(k-1)        (eq. 94: self-recurrence v13 v14 v23 v24,
    O1_2 = H(N1_2) + v14 O1_2(k-1) + v32 O2_2(k-1)         recurrence from layer-2 outputs
    O1_3 = H(N1_3) + v23 O1_3(k-1) + v41 O2_3(k-1)         v31 v32 v41 v42 -- the off-block entries
    O1_4 = H(N1_4) + v24 O1_4(k-1) + v42 O2_4(k-1)         of the 4x4 matrix)
    O2_1 = vv11 O1_1 + vv12 O1_4 + vv13 O2_1(k-1) + vv14 T(k-1)    (eq. 96, printed v13 v14 read
    O2_4 = vv21 O1_1 + vv22 O1_4 + vv23 O2_4(k-1) + vv24 T(k-1)     as vv13 vv14)
    O2_2 = vv31 O1_2 + vv32 O1_3 + vv33 O2_2(k-1) + vv34 T(k-1)    (eq. 97)
    O2_3 = vv41 O1_2 + vv42 O1_3 + vv43 O2_3(k-1) + vv44 T(k-1)
    V = T(k) = T(k-1) + w1 O2_1 + w2 O2_2 + w3 O2_3 + w4 O2_4     (eq. 98, incremental)

The pairing follows the paper: eq. 96 pairs O1_1 (P1/I) with O1_4 (P2/D), eq. 97 pairs O1_2 (P1/I)
with O1_3 (P2/D). Layer 2 is linear (no activation is printed). Parameter order: kp1 ki kp2 kd,
v11..v44 and vv11..vv44 in row order (the printed matrices' indices), w1..w4.

Bounds: :mod:`nn_pid_controller.bounds` (the reasoning is in its docstring).

NN+PID (eqs. 99-112), 31 parameters per joint
---------------------------------------------
    N1(k) = v [e(k), e(k-1), e(k-2)] + N1(k-1)       O1 = H(N1)       (eqs. 99-100)
    N2(k) = vv O1(k) + N2(k-1)                       O2 = H(N2)       (eqs. 101-102)
    O3 = w O2                                                         (eq. 104, O_3^3 read as O_3^2)
    P = e(k),  I = sum_{j<=k} h e(j),  f(k) = a f(k-1) + (1 - a) e(k), a = exp(-n h),
    D = (f(k) - f(k-1)) / h                                           (eqs. 105-108)
    V = kp (O3_1 + P) + ki (O3_2 + I) + kd (O3_3 + D)                 (eqs. 109-112)

The filter f = N/(s+N) e (eq. 107) is discretized exactly: the solution of f' = n (e - f) over one
step with e held at its newest sample e(k) (zero-order-hold exact, pole a = exp(-n h) equal to the
continuous pole for every n, DC gain 1, stable for every n >= 0 unlike forward Euler for n h > 2).
Holding e(k) rather than e(k-1) (the strictly causal ZOH equivalent) avoids an extra one-sample
delay in D; the sample e(k) is available when V(k) is computed. Parameter order: kp ki kd n,
v11..v33, vv11..vv33, w11..w33 (row-major).

Bounds: :mod:`nn_pid_controller.bounds` (the reasoning is in its docstring).

ELNN-PID (eqs. 113-122), 48 parameters per joint
------------------------------------------------
    P = kp e(k),  I = ki sum_{j<=k} h e(j),  D = kd (e(k) - e(k-1)) / h      (eqs. 113-115)
    N1 = v [P, I, D]                                                           (eq. 116)
    C1(k) = O1(k-1) + p .* C1(k-1)        O1 = H(N1) + vc C1(k)                (eqs. 117-118)
    C2(k) = O2(k-1) + pp .* C2(k-1)       O2 = vv O1 + vvc C2(k)               (eqs. 120-121)
    V = T = w . O2                                                             (eq. 122)

Eq. 121's first entry of the context matrix prints vv11; it is vvc11. Parameter order: kp ki kd,
v11..v33, vc11..vc33, p1..p3, vv11..vv33, vvc11..vvc33, pp1..pp3, w1..w3.

Bounds: :mod:`nn_pid_controller.bounds` (the reasoning is in its docstring).
"""

import numpy as np
from numba import njit


def names(prefix, rows, cols):
    return tuple(f"{prefix}{i}{j}" for i in range(1, rows + 1) for j in range(1, cols + 1))


# ----------------------------------------------------------------------------------------------
# NN-PIPD
# ----------------------------------------------------------------------------------------------
NN_PIPD_PARAMS = ("kp1", "ki", "kp2", "kd") + names("v", 4, 4) + names("vv", 4, 4) + (
    "w1", "w2", "w3", "w4")
PIPD_V_FF = ("v11", "v12", "v21", "v22", "v33", "v34", "v43", "v44")
PIPD_V_SELF = ("v13", "v14", "v23", "v24")
PIPD_V_FROM2 = ("v31", "v32", "v41", "v42")
PIPD_VV_FF = ("vv11", "vv12", "vv21", "vv22", "vv31", "vv32", "vv41", "vv42")
PIPD_VV_SELF = ("vv13", "vv23", "vv33", "vv43")
PIPD_VV_T = ("vv14", "vv24", "vv34", "vv44")
# e(k-1), integral sum, O1_1..O1_4 (k-1), O2_1..O2_4 (k-1), T(k-1), started flag
NN_PIPD_STATE = 12


#: exp's argument is clamped at this value: e^700 ~ 1e304 is finite, and 1 / (1 + e^700) is 0 to double
#: precision, so the clamp changes no result and e^-x never overflows.
#: The steps use only arithmetic and NumPy ufuncs (no branch on a value), so that with
#: NUMBA_DISABLE_JIT=1 the same source runs vectorized over episodes (the benchmark's NumPy reference).
#: There, reading ``x = s[i]`` gives a view, not a copy: every state entry is read before it is written.
_EXP_CLAMP = 700.0


@njit(cache=True, inline="always")
def _h_pipd(x):
    """H(x) = 4 / (1 + e^-x) - 2 (eq. 95); range (-2, 2), slope 1 at 0. NaN propagates."""
    return 4.0 / (1.0 + np.exp(-np.maximum(x, -_EXP_CLAMP))) - 2.0


@njit(cache=True, inline="always")
def _h_sig(x):
    """H(x) = 2 / (1 + e^-x) - 1 (eqs. 103, 119); range (-1, 1), slope 1/2 at 0. NaN propagates."""
    return 2.0 / (1.0 + np.exp(-np.maximum(x, -_EXP_CLAMP))) - 1.0


@njit(cache=True)
def nn_pipd_step(p, s, e, h):
    """One step of NN-PIPD (eqs. 89-98) for one joint; see the module docstring."""
    # first hidden layer: P1, I, P2, D (eqs. 89-92)
    first = 1.0 - s[11]                 # 1.0 on the first step with derivative_start = first_error
    e1 = s[0] + first * (e - s[0])      # e(k-1)
    isum = s[1] + h * e
    pp1 = p[0] * e
    ii = p[1] * isum
    pp2 = p[2] * e
    dd = p[3] * (e - e1) / h
    # second layer (eqs. 93-94); p[4:20] = v11..v44 in row order
    o11 = _h_pipd(p[4] * pp1 + p[5] * ii) + p[6] * s[2] + p[12] * s[6]
    o12 = _h_pipd(p[8] * pp1 + p[9] * ii) + p[7] * s[3] + p[13] * s[7]
    o13 = _h_pipd(p[14] * pp2 + p[15] * dd) + p[10] * s[4] + p[16] * s[8]
    o14 = _h_pipd(p[18] * pp2 + p[19] * dd) + p[11] * s[5] + p[17] * s[9]
    # third layer (eqs. 96-97); p[20:36] = vv11..vv44 in row order
    t_prev = s[10]
    o21 = p[20] * o11 + p[21] * o14 + p[22] * s[6] + p[23] * t_prev
    o24 = p[24] * o11 + p[25] * o14 + p[26] * s[9] + p[27] * t_prev
    o22 = p[28] * o12 + p[29] * o13 + p[30] * s[7] + p[31] * t_prev
    o23 = p[32] * o12 + p[33] * o13 + p[34] * s[8] + p[35] * t_prev
    # incremental output (eq. 98)
    t = t_prev + p[36] * o21 + p[37] * o22 + p[38] * o23 + p[39] * o24
    s[0] = e
    s[1] = isum
    s[2] = o11
    s[3] = o12
    s[4] = o13
    s[5] = o14
    s[6] = o21
    s[7] = o22
    s[8] = o23
    s[9] = o24
    s[10] = t
    s[11] = 1.0
    return t


# ----------------------------------------------------------------------------------------------
# NN+PID
# ----------------------------------------------------------------------------------------------
NN_PID_PARAMS = ("kp", "ki", "kd", "n") + names("v", 3, 3) + names("vv", 3, 3) + names("w", 3, 3)
# e(k-1), e(k-2), N1_1..N1_3 (k-1), N2_1..N2_3 (k-1), integral sum, f(k-1), started flag
NN_PID_STATE = 11


@njit(cache=True)
def nn_pid_step(p, s, e, h):
    """One step of NN+PID (eqs. 99-112) for one joint; see the module docstring."""
    first = 1.0 - s[10]                 # 1.0 on the first step with derivative_start = first_error
    e1 = s[0] + first * (e - s[0])      # e(k-1)
    e2 = s[1] + first * (e - s[1])      # e(k-2)
    # first hidden layer, accumulated net input (eqs. 99-100); p[4:13] = v11..v33
    n11 = s[2] + p[4] * e + p[5] * e1 + p[6] * e2
    n12 = s[3] + p[7] * e + p[8] * e1 + p[9] * e2
    n13 = s[4] + p[10] * e + p[11] * e1 + p[12] * e2
    o11 = _h_sig(n11)
    o12 = _h_sig(n12)
    o13 = _h_sig(n13)
    # second hidden layer (eqs. 101-102); p[13:22] = vv11..vv33
    n21 = s[5] + p[13] * o11 + p[14] * o12 + p[15] * o13
    n22 = s[6] + p[16] * o11 + p[17] * o12 + p[18] * o13
    n23 = s[7] + p[19] * o11 + p[20] * o12 + p[21] * o13
    o21 = _h_sig(n21)
    o22 = _h_sig(n22)
    o23 = _h_sig(n23)
    # linear third layer (eq. 104); p[22:31] = w11..w33
    o31 = p[22] * o21 + p[23] * o22 + p[24] * o23
    o32 = p[25] * o21 + p[26] * o22 + p[27] * o23
    o33 = p[28] * o21 + p[29] * o22 + p[30] * o23
    # P, I, filtered D (eqs. 105-108)
    isum = s[8] + h * e
    a = np.exp(-p[3] * h)
    f_prev = s[9] + first * (e - s[9])  # f(k-1)
    f = a * f_prev + (1.0 - a) * e
    d = (f - f_prev) / h
    s[1] = e1
    s[0] = e
    s[2] = n11
    s[3] = n12
    s[4] = n13
    s[5] = n21
    s[6] = n22
    s[7] = n23
    s[8] = isum
    s[9] = f
    s[10] = 1.0
    # eqs. 109-112
    return p[0] * (o31 + e) + p[1] * (o32 + isum) + p[2] * (o33 + d)


# ----------------------------------------------------------------------------------------------
# ELNN-PID
# ----------------------------------------------------------------------------------------------
ELNN_PID_PARAMS = (("kp", "ki", "kd") + names("v", 3, 3) + names("vc", 3, 3) + ("p1", "p2", "p3")
                   + names("vv", 3, 3) + names("vvc", 3, 3) + ("pp1", "pp2", "pp3")
                   + ("w1", "w2", "w3"))
# e(k-1), integral sum, O1_1..3 (k-1), C1_1..3 (k-1), O2_1..3 (k-1), C2_1..3 (k-1), started flag
ELNN_PID_STATE = 15


@njit(cache=True)
def elnn_pid_step(p, s, e, h):
    """One step of ELNN-PID (eqs. 113-122) for one joint; see the module docstring."""
    # P, I, D nodes (eqs. 113-115)
    first = 1.0 - s[14]                 # 1.0 on the first step with derivative_start = first_error
    e1 = s[0] + first * (e - s[0])      # e(k-1)
    isum = s[1] + h * e
    pn = p[0] * e
    inn = p[1] * isum
    dn = p[2] * (e - e1) / h
    # context of layer 1 (eq. 117); p[21:24] = p1..p3
    c11 = s[2] + p[21] * s[5]
    c12 = s[3] + p[22] * s[6]
    c13 = s[4] + p[23] * s[7]
    # layer 1 (eqs. 116, 118); p[3:12] = v11..v33, p[12:21] = vc11..vc33
    o11 = _h_sig(p[3] * pn + p[4] * inn + p[5] * dn) + p[12] * c11 + p[13] * c12 + p[14] * c13
    o12 = _h_sig(p[6] * pn + p[7] * inn + p[8] * dn) + p[15] * c11 + p[16] * c12 + p[17] * c13
    o13 = _h_sig(p[9] * pn + p[10] * inn + p[11] * dn) + p[18] * c11 + p[19] * c12 + p[20] * c13
    # context of layer 2 (eq. 120); p[42:45] = pp1..pp3
    c21 = s[8] + p[42] * s[11]
    c22 = s[9] + p[43] * s[12]
    c23 = s[10] + p[44] * s[13]
    # layer 2 (eq. 121); p[24:33] = vv11..vv33, p[33:42] = vvc11..vvc33
    o21 = (p[24] * o11 + p[25] * o12 + p[26] * o13
           + p[33] * c21 + p[34] * c22 + p[35] * c23)
    o22 = (p[27] * o11 + p[28] * o12 + p[29] * o13
           + p[36] * c21 + p[37] * c22 + p[38] * c23)
    o23 = (p[30] * o11 + p[31] * o12 + p[32] * o13
           + p[39] * c21 + p[40] * c22 + p[41] * c23)
    s[0] = e
    s[1] = isum
    s[2] = o11
    s[3] = o12
    s[4] = o13
    s[5] = c11
    s[6] = c12
    s[7] = c13
    s[8] = o21
    s[9] = o22
    s[10] = o23
    s[11] = c21
    s[12] = c22
    s[13] = c23
    s[14] = 1.0
    # output (eq. 122); p[45:48] = w1..w3
    return p[45] * o21 + p[46] * o22 + p[47] * o23
