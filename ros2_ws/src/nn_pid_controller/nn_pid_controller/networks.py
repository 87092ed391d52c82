"""The paper's three NN-enhanced PID controllers (section 4, eqs. 89-122), in discrete time.

Per controller: the per-joint parameter names ``*_PARAMS``, the state size ``*_STATE`` (the last
entry the ``started`` flag), the lane step ``*_lane(p, s, l, e, h) -> v`` (``p[i, l]``,
``s[i, l]``: parameter and state entry i of lane l, the state updated in place) and
``*_step(p, s, e, h) -> v``, a lane of one. A step allocates nothing, never raises and never
branches on a value. The equations, the paper's ambiguities and how they are read, initial
conditions, activations and the lane convention: ``docs/controllers.md``, sections 1 and 3-5.
"""

from numba import njit

from manipulator_sim.vecmath import exp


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


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def _h_pipd(x):
    """H(x) = 4 / (1 + e^-x) - 2 (eq. 95); range (-2, 2), slope 1 at 0. NaN propagates."""
    return 4.0 / (1.0 + exp(-x)) - 2.0


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def _h_sig(x):
    """H(x) = 2 / (1 + e^-x) - 1 (eqs. 103, 119); range (-1, 1), slope 1/2 at 0. NaN propagates."""
    return 2.0 / (1.0 + exp(-x)) - 1.0


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def nn_pipd_lane(p, s, l, e, h):
    """One step of NN-PIPD (eqs. 89-98) for lane l (one joint of one episode);
    ``docs/controllers.md``, section 3.
    """
    # first hidden layer: P1, I, P2, D (eqs. 89-92)
    first = 1.0 - s[11, l]              # 1.0 on the first step with derivative_start = first_error
    e1 = s[0, l] + first * (e - s[0, l])  # e(k-1)
    isum = s[1, l] + h * e
    pp1 = p[0, l] * e
    ii = p[1, l] * isum
    pp2 = p[2, l] * e
    dd = p[3, l] * (e - e1) / h
    # second layer (eqs. 93-94); p[4:20] = v11..v44 in row order
    o11 = _h_pipd(p[4, l] * pp1 + p[5, l] * ii) + p[6, l] * s[2, l] + p[12, l] * s[6, l]
    o12 = _h_pipd(p[8, l] * pp1 + p[9, l] * ii) + p[7, l] * s[3, l] + p[13, l] * s[7, l]
    o13 = _h_pipd(p[14, l] * pp2 + p[15, l] * dd) + p[10, l] * s[4, l] + p[16, l] * s[8, l]
    o14 = _h_pipd(p[18, l] * pp2 + p[19, l] * dd) + p[11, l] * s[5, l] + p[17, l] * s[9, l]
    # third layer (eqs. 96-97); p[20:36] = vv11..vv44 in row order
    t_prev = s[10, l]
    o21 = p[20, l] * o11 + p[21, l] * o14 + p[22, l] * s[6, l] + p[23, l] * t_prev
    o24 = p[24, l] * o11 + p[25, l] * o14 + p[26, l] * s[9, l] + p[27, l] * t_prev
    o22 = p[28, l] * o12 + p[29, l] * o13 + p[30, l] * s[7, l] + p[31, l] * t_prev
    o23 = p[32, l] * o12 + p[33, l] * o13 + p[34, l] * s[8, l] + p[35, l] * t_prev
    # incremental output (eq. 98)
    t = t_prev + p[36, l] * o21 + p[37, l] * o22 + p[38, l] * o23 + p[39, l] * o24
    s[0, l] = e
    s[1, l] = isum
    s[2, l] = o11
    s[3, l] = o12
    s[4, l] = o13
    s[5, l] = o14
    s[6, l] = o21
    s[7, l] = o22
    s[8, l] = o23
    s[9, l] = o24
    s[10, l] = t
    s[11, l] = 1.0
    return t


@njit(cache=True, error_model="numpy")
def nn_pipd_step(p, s, e, h):
    """:func:`nn_pipd_lane` for one joint: ``p`` (n_params,) and ``s`` (n_state,) contiguous 1-D
    arrays (``s`` is updated in place); returns V.
    """
    return nn_pipd_lane(p.reshape((p.size, 1)), s.reshape((s.size, 1)), 0, e, h)


# ----------------------------------------------------------------------------------------------
# NN+PID
# ----------------------------------------------------------------------------------------------
NN_PID_PARAMS = ("kp", "ki", "kd", "n") + names("v", 3, 3) + names("vv", 3, 3) + names("w", 3, 3)
# e(k-1), e(k-2), N1_1..N1_3 (k-1), N2_1..N2_3 (k-1), integral sum, f(k-1), started flag
NN_PID_STATE = 11


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def nn_pid_lane(p, s, l, e, h):
    """One step of NN+PID (eqs. 99-112) for lane l (one joint of one episode);
    ``docs/controllers.md``, section 4.
    """
    first = 1.0 - s[10, l]              # 1.0 on the first step with derivative_start = first_error
    e1 = s[0, l] + first * (e - s[0, l])  # e(k-1)
    e2 = s[1, l] + first * (e - s[1, l])  # e(k-2)
    # first hidden layer, accumulated net input (eqs. 99-100); p[4:13] = v11..v33
    n11 = s[2, l] + p[4, l] * e + p[5, l] * e1 + p[6, l] * e2
    n12 = s[3, l] + p[7, l] * e + p[8, l] * e1 + p[9, l] * e2
    n13 = s[4, l] + p[10, l] * e + p[11, l] * e1 + p[12, l] * e2
    o11 = _h_sig(n11)
    o12 = _h_sig(n12)
    o13 = _h_sig(n13)
    # second hidden layer (eqs. 101-102); p[13:22] = vv11..vv33
    n21 = s[5, l] + p[13, l] * o11 + p[14, l] * o12 + p[15, l] * o13
    n22 = s[6, l] + p[16, l] * o11 + p[17, l] * o12 + p[18, l] * o13
    n23 = s[7, l] + p[19, l] * o11 + p[20, l] * o12 + p[21, l] * o13
    o21 = _h_sig(n21)
    o22 = _h_sig(n22)
    o23 = _h_sig(n23)
    # linear third layer (eq. 104); p[22:31] = w11..w33
    o31 = p[22, l] * o21 + p[23, l] * o22 + p[24, l] * o23
    o32 = p[25, l] * o21 + p[26, l] * o22 + p[27, l] * o23
    o33 = p[28, l] * o21 + p[29, l] * o22 + p[30, l] * o23
    # P, I, filtered D (eqs. 105-108)
    isum = s[8, l] + h * e
    a = exp(-p[3, l] * h)
    f_prev = s[9, l] + first * (e - s[9, l])  # f(k-1)
    f = a * f_prev + (1.0 - a) * e
    d = (f - f_prev) / h
    s[1, l] = e1
    s[0, l] = e
    s[2, l] = n11
    s[3, l] = n12
    s[4, l] = n13
    s[5, l] = n21
    s[6, l] = n22
    s[7, l] = n23
    s[8, l] = isum
    s[9, l] = f
    s[10, l] = 1.0
    # eqs. 109-112
    return p[0, l] * (o31 + e) + p[1, l] * (o32 + isum) + p[2, l] * (o33 + d)


@njit(cache=True, error_model="numpy")
def nn_pid_step(p, s, e, h):
    """:func:`nn_pid_lane` for one joint: ``p`` (n_params,) and ``s`` (n_state,) contiguous 1-D
    arrays (``s`` is updated in place); returns V.
    """
    return nn_pid_lane(p.reshape((p.size, 1)), s.reshape((s.size, 1)), 0, e, h)


# ----------------------------------------------------------------------------------------------
# ELNN-PID
# ----------------------------------------------------------------------------------------------
ELNN_PID_PARAMS = (("kp", "ki", "kd") + names("v", 3, 3) + names("vc", 3, 3) + ("p1", "p2", "p3")
                   + names("vv", 3, 3) + names("vvc", 3, 3) + ("pp1", "pp2", "pp3")
                   + ("w1", "w2", "w3"))
# e(k-1), integral sum, O1_1..3 (k-1), C1_1..3 (k-1), O2_1..3 (k-1), C2_1..3 (k-1), started flag
ELNN_PID_STATE = 15


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def elnn_pid_lane(p, s, l, e, h):
    """One step of ELNN-PID (eqs. 113-122) for lane l (one joint of one episode);
    ``docs/controllers.md``, section 5.
    """
    # P, I, D nodes (eqs. 113-115)
    first = 1.0 - s[14, l]              # 1.0 on the first step with derivative_start = first_error
    e1 = s[0, l] + first * (e - s[0, l])  # e(k-1)
    isum = s[1, l] + h * e
    pn = p[0, l] * e
    inn = p[1, l] * isum
    dn = p[2, l] * (e - e1) / h
    # context of layer 1 (eq. 117); p[21:24] = p1..p3
    c11 = s[2, l] + p[21, l] * s[5, l]
    c12 = s[3, l] + p[22, l] * s[6, l]
    c13 = s[4, l] + p[23, l] * s[7, l]
    # layer 1 (eqs. 116, 118); p[3:12] = v11..v33, p[12:21] = vc11..vc33
    o11 = (_h_sig(p[3, l] * pn + p[4, l] * inn + p[5, l] * dn)
           + p[12, l] * c11 + p[13, l] * c12 + p[14, l] * c13)
    o12 = (_h_sig(p[6, l] * pn + p[7, l] * inn + p[8, l] * dn)
           + p[15, l] * c11 + p[16, l] * c12 + p[17, l] * c13)
    o13 = (_h_sig(p[9, l] * pn + p[10, l] * inn + p[11, l] * dn)
           + p[18, l] * c11 + p[19, l] * c12 + p[20, l] * c13)
    # context of layer 2 (eq. 120); p[42:45] = pp1..pp3
    c21 = s[8, l] + p[42, l] * s[11, l]
    c22 = s[9, l] + p[43, l] * s[12, l]
    c23 = s[10, l] + p[44, l] * s[13, l]
    # layer 2 (eq. 121); p[24:33] = vv11..vv33, p[33:42] = vvc11..vvc33
    o21 = (p[24, l] * o11 + p[25, l] * o12 + p[26, l] * o13
           + p[33, l] * c21 + p[34, l] * c22 + p[35, l] * c23)
    o22 = (p[27, l] * o11 + p[28, l] * o12 + p[29, l] * o13
           + p[36, l] * c21 + p[37, l] * c22 + p[38, l] * c23)
    o23 = (p[30, l] * o11 + p[31, l] * o12 + p[32, l] * o13
           + p[39, l] * c21 + p[40, l] * c22 + p[41, l] * c23)
    s[0, l] = e
    s[1, l] = isum
    s[2, l] = o11
    s[3, l] = o12
    s[4, l] = o13
    s[5, l] = c11
    s[6, l] = c12
    s[7, l] = c13
    s[8, l] = o21
    s[9, l] = o22
    s[10, l] = o23
    s[11, l] = c21
    s[12, l] = c22
    s[13, l] = c23
    s[14, l] = 1.0
    # output (eq. 122); p[45:48] = w1..w3
    return p[45, l] * o21 + p[46, l] * o22 + p[47, l] * o23


@njit(cache=True, error_model="numpy")
def elnn_pid_step(p, s, e, h):
    """:func:`elnn_pid_lane` for one joint: ``p`` (n_params,) and ``s`` (n_state,) contiguous 1-D
    arrays (``s`` is updated in place); returns V.
    """
    return elnn_pid_lane(p.reshape((p.size, 1)), s.reshape((s.size, 1)), 0, e, h)

