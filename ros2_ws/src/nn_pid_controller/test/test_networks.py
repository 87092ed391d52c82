"""The compiled controller steps against plain transcriptions of the paper's equations.

The reference implementations below are written here, from the paper (eqs. 89-122 with the readings
of docs/controllers.md), on scalars and Python lists with explicit loops and explicit sums over the
whole history (sum_{j=0}^{k} h e(j) is recomputed every step). They share no code with
``networks.py``: parameters are looked up by NAME in a dict, so a wrong name -> role mapping in the
compiled code fails too. The error history before the start follows ``history`` (the
``derivative_start`` convention): ``zero`` -- e(-1) = e(-2) = f(-1) = 0 (the paper), or
``first_error`` -- all of them e(0) (no derivative kick).
"""
import math

import numpy as np
import pytest

from nn_pid_controller import networks
from nn_pid_controller.bounds import default_bounds, search_space
from nn_pid_controller.controllers import (
    CONTROLLERS,
    DERIVATIVE_START,
    P_MAX,
    S_MAX,
    controller_step,
    get_spec,
)

H_STEP = 1e-3
N_STEPS = 400


def h4(x):  # eq. 95
    return 4.0 / (1.0 + np.exp(-x)) - 2.0


def h2(x):  # eqs. 103, 119
    return 2.0 / (1.0 + np.exp(-x)) - 1.0


# ----------------------------------------------------------------------------------------------
# Plain transcriptions
# ----------------------------------------------------------------------------------------------

def before(e, history):
    """e(k) for k < 0 under the convention ``history``."""
    return 0.0 if history == "zero" else e[0]


def ref_nn_pipd(prm, e, h, history="zero"):
    """Eqs. 89-98. prm: dict name -> value. e: list of errors. Returns the list of T(k)."""
    n = len(e)
    O1 = [[0.0] * 4 for _ in range(n)]   # O1[k][i] = O^1_{i+1}(k)
    O2 = [[0.0] * 4 for _ in range(n)]   # O2[k][i] = O^2_{i+1}(k)
    T = [0.0] * n
    for k in range(n):
        e_km1 = e[k - 1] if k >= 1 else before(e, history)
        P1 = prm["kp1"] * e[k]                                          # (89)
        I = prm["ki"] * sum(h * e[j] for j in range(k + 1))             # (90)
        P2 = prm["kp2"] * e[k]                                          # (91)
        D = prm["kd"] * (e[k] - e_km1) / h                              # (92)
        Vm = [[prm["v11"], prm["v12"], 0.0, 0.0],                       # (93)
              [prm["v21"], prm["v22"], 0.0, 0.0],
              [0.0, 0.0, prm["v33"], prm["v34"]],
              [0.0, 0.0, prm["v43"], prm["v44"]]]
        x = [P1, I, P2, D]
        N1 = [sum(Vm[i][c] * x[c] for c in range(4)) for i in range(4)]
        O1p = O1[k - 1] if k >= 1 else [0.0] * 4
        O2p = O2[k - 1] if k >= 1 else [0.0] * 4
        Tp = T[k - 1] if k >= 1 else 0.0
        self_w = [prm["v13"], prm["v14"], prm["v23"], prm["v24"]]       # (94)
        from2_w = [prm["v31"], prm["v32"], prm["v41"], prm["v42"]]
        for i in range(4):
            O1[k][i] = h4(N1[i]) + self_w[i] * O1p[i] + from2_w[i] * O2p[i]
        # (96): [O^2_1, O^2_4] from [O^1_1, O^1_4]
        O2[k][0] = (prm["vv11"] * O1[k][0] + prm["vv12"] * O1[k][3]
                    + prm["vv13"] * O2p[0] + prm["vv14"] * Tp)
        O2[k][3] = (prm["vv21"] * O1[k][0] + prm["vv22"] * O1[k][3]
                    + prm["vv23"] * O2p[3] + prm["vv24"] * Tp)
        # (97): [O^2_2, O^2_3] from [O^1_2, O^1_3]
        O2[k][1] = (prm["vv31"] * O1[k][1] + prm["vv32"] * O1[k][2]
                    + prm["vv33"] * O2p[1] + prm["vv34"] * Tp)
        O2[k][2] = (prm["vv41"] * O1[k][1] + prm["vv42"] * O1[k][2]
                    + prm["vv43"] * O2p[2] + prm["vv44"] * Tp)
        # (98)
        T[k] = Tp + sum(prm[f"w{i + 1}"] * O2[k][i] for i in range(4))
    return T


def ref_nn_pid(prm, e, h, history="zero"):
    """Eqs. 99-112, derivative filter f(k) = a f(k-1) + (1 - a) e(k), a = exp(-N h)."""
    n = len(e)
    N1 = [[0.0] * 3 for _ in range(n)]
    N2 = [[0.0] * 3 for _ in range(n)]
    f = [0.0] * n
    out = []
    a = math.exp(-prm["n"] * h)
    for k in range(n):
        x = [e[k], e[k - 1] if k >= 1 else before(e, history),
             e[k - 2] if k >= 2 else before(e, history)]
        N1p = N1[k - 1] if k >= 1 else [0.0] * 3
        N2p = N2[k - 1] if k >= 1 else [0.0] * 3
        for i in range(3):                                                           # (99)
            N1[k][i] = sum(prm[f"v{i + 1}{c + 1}"] * x[c] for c in range(3)) + N1p[i]
        O1 = [h2(N1[k][i]) for i in range(3)]                                        # (100)
        for i in range(3):                                                           # (101)
            N2[k][i] = sum(prm[f"vv{i + 1}{c + 1}"] * O1[c] for c in range(3)) + N2p[i]
        O2 = [h2(N2[k][i]) for i in range(3)]                                        # (102)
        O3 = [sum(prm[f"w{i + 1}{c + 1}"] * O2[c] for c in range(3)) for i in range(3)]  # (104)
        P = e[k]                                                                     # (105)
        I = sum(h * e[j] for j in range(k + 1))                                      # (106)
        fp = f[k - 1] if k >= 1 else before(e, history)
        f[k] = a * fp + (1.0 - a) * e[k]                                             # (107)
        D = (f[k] - fp) / h                                                          # (108)
        u1 = prm["kp"] * (O3[0] + P)                                                 # (109)
        u2 = prm["ki"] * (O3[1] + I)                                                 # (110)
        u3 = prm["kd"] * (O3[2] + D)                                                 # (111)
        out.append(u1 + u2 + u3)                                                     # (112)
    return out


def ref_elnn_pid(prm, e, h, history="zero"):
    """Eqs. 113-122 (eq. 121's vv11 in the context matrix read as vvc11)."""
    n = len(e)
    O1 = [[0.0] * 3 for _ in range(n)]
    O2 = [[0.0] * 3 for _ in range(n)]
    C1 = [[0.0] * 3 for _ in range(n)]
    C2 = [[0.0] * 3 for _ in range(n)]
    out = []
    for k in range(n):
        e_km1 = e[k - 1] if k >= 1 else before(e, history)
        x = [prm["kp"] * e[k],                                            # (113)
             prm["ki"] * sum(h * e[j] for j in range(k + 1)),             # (114)
             prm["kd"] * (e[k] - e_km1) / h]                              # (115)
        N1 = [sum(prm[f"v{i + 1}{c + 1}"] * x[c] for c in range(3)) for i in range(3)]  # (116)
        O1p = O1[k - 1] if k >= 1 else [0.0] * 3
        C1p = C1[k - 1] if k >= 1 else [0.0] * 3
        O2p = O2[k - 1] if k >= 1 else [0.0] * 3
        C2p = C2[k - 1] if k >= 1 else [0.0] * 3
        for i in range(3):                                                               # (117)
            C1[k][i] = O1p[i] + prm[f"p{i + 1}"] * C1p[i]
        for i in range(3):                                                               # (118)
            O1[k][i] = h2(N1[i]) + sum(prm[f"vc{i + 1}{c + 1}"] * C1[k][c] for c in range(3))
        for i in range(3):                                                               # (120)
            C2[k][i] = O2p[i] + prm[f"pp{i + 1}"] * C2p[i]
        for i in range(3):                                                               # (121)
            O2[k][i] = (sum(prm[f"vv{i + 1}{c + 1}"] * O1[k][c] for c in range(3))
                        + sum(prm[f"vvc{i + 1}{c + 1}"] * C2[k][c] for c in range(3)))
        out.append(sum(prm[f"w{i + 1}"] * O2[k][i] for i in range(3)))                  # (122)
    return out


REFS = {"nn_pipd": ref_nn_pipd, "nn_pid": ref_nn_pid, "elnn_pid": ref_elnn_pid}
STEPS = {"nn_pipd": networks.nn_pipd_step, "nn_pid": networks.nn_pid_step,
         "elnn_pid": networks.elnn_pid_step}


def run_compiled(name, prm, e, h, history="zero"):
    spec = get_spec(name)
    p = np.array([prm[n] for n in spec.param_names], dtype=np.float64)
    s = spec.init_state(history)[0, :spec.n_state].copy()
    return [STEPS[name](p, s, float(ek), h) for ek in e]


def random_error(rng, n):
    """A smooth part (so the derivative nodes are not always saturated) plus white noise."""
    t = np.arange(n) * H_STEP
    smooth = 0.15 * np.sin(2 * np.pi * rng.uniform(0.5, 3.0) * t + rng.uniform(0, 6.3))
    walk = np.cumsum(rng.normal(0.0, 2e-4, n))
    return (smooth + walk + rng.normal(0.0, 1e-4, n)).tolist()


def params_in_bounds(name, rng):
    spec = get_spec(name)
    b = default_bounds(spec)
    return {n: rng.uniform(b[n].lo, b[n].hi) for n in spec.param_names}


def params_signed(name, rng, scale):
    """Every parameter of either sign (outside the default bounds on purpose), magnitude <= scale;
    the derivative-filter N stays positive.
    """
    spec = get_spec(name)
    prm = {n: rng.uniform(-scale, scale) for n in spec.param_names}
    if name == "nn_pid":
        prm["n"] = rng.uniform(5.0, 900.0)
    return prm


def assert_close(got, want, what):
    """Equal to rounding: 1e-11 relative to max(1, |V|). The compiled steps may fuse a multiply and
    an add into one FMA (``fastmath={"contract"}``), which rounds differently from the plain Python
    transcription; through NN+PID's accumulating net inputs the difference grows to ~2e-12 over 400
    steps (measured). A wrong coefficient, sign or index gives errors above 1e-6.
    """
    got, want = np.asarray(got), np.asarray(want)
    assert np.all(np.isfinite(want)), f"{what}: the reference itself is not finite"
    err = np.abs(got - want) / np.maximum(1.0, np.abs(want))
    k = int(np.argmax(err))
    assert err[k] <= 1e-11, f"{what}: step {k}: compiled {got[k]!r} vs paper {want[k]!r}"


# ----------------------------------------------------------------------------------------------
# Tests
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("history", DERIVATIVE_START)
@pytest.mark.parametrize("name", list(REFS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_step_matches_paper_in_bounds(name, seed, history):
    rng = np.random.default_rng(100 + seed)
    prm = params_in_bounds(name, rng)
    e = random_error(rng, N_STEPS)
    got = run_compiled(name, prm, e, H_STEP, history)
    want = REFS[name](prm, e, H_STEP, history)
    assert np.std(want) > 1e-6, "degenerate test: the output does not move"
    assert_close(got, want, f"{name} seed {seed} {history}")


@pytest.mark.parametrize("name", ["pid", "nn_pid"])
def test_derivative_kick_only_with_zero_history(name):
    """A pure derivative controller (pid: d only; nn_pid: kd only with an all-pass filter) answers
    the first error e(0) with 0 under ``first_error`` and with d e(0) / h under ``zero``.
    """
    from nn_pid_controller.controllers import pid_step

    spec = get_spec(name)
    p = np.zeros(spec.n_params)
    if name == "pid":
        p[spec.param_names.index("d")] = 2.0
        step = pid_step
    else:
        p[spec.param_names.index("kd")] = 2.0
        p[spec.param_names.index("n")] = 1e9  # a = exp(-N h) = 0: f(k) = e(k)
        step = networks.nn_pid_step
    e0 = 0.1
    v_first = step(p, spec.init_state("first_error")[0, :spec.n_state].copy(), e0, H_STEP)
    v_zero = step(p, spec.init_state("zero")[0, :spec.n_state].copy(), e0, H_STEP)
    assert v_first == 0.0
    assert v_zero == pytest.approx(2.0 * e0 / H_STEP, rel=1e-9)


@pytest.mark.parametrize("name", list(REFS))
@pytest.mark.parametrize("seed", [0, 1])
def test_step_matches_paper_signed_params_other_h(name, seed):
    """Parameters of both signs (so a sign slip or an abs() shows) and h = 2 ms (h is not
    hard-coded).
    """
    rng = np.random.default_rng(200 + seed)
    prm = params_signed(name, rng, 0.4)
    e = random_error(rng, 300)
    got = run_compiled(name, prm, e, 2e-3)
    want = REFS[name](prm, e, 2e-3)
    assert np.std(want) > 1e-6
    assert_close(got, want, f"{name} signed seed {seed}")


@pytest.mark.parametrize("name", list(REFS))
def test_each_parameter_matters(name):
    """Perturbing any single parameter changes the output (catches a parameter the step ignores,
    or two names read from the same slot).
    """
    rng = np.random.default_rng(7)
    prm = params_signed(name, rng, 0.4)
    e = random_error(rng, 60)
    base = np.array(run_compiled(name, prm, e, H_STEP))
    for n in get_spec(name).param_names:
        q = dict(prm)
        q[n] += 0.05
        out = np.array(run_compiled(name, q, e, H_STEP))
        assert np.max(np.abs(out - base)) > 1e-9, f"{name}: parameter '{n}' has no effect"


def test_nn_pid_zero_network_is_pid():
    """With v = vv = w = 0, NN+PID is the PID of eqs. 105-112 (hand-written here)."""
    kp, ki, kd, n = 675.0, 3375.0, 45.0, 300.0
    prm = {name: 0.0 for name in networks.NN_PID_PARAMS}
    prm.update(kp=kp, ki=ki, kd=kd, n=n)
    rng = np.random.default_rng(3)
    e = random_error(rng, N_STEPS)
    h = H_STEP
    want, integral, f_prev = [], 0.0, 0.0
    a = math.exp(-n * h)
    for ek in e:
        integral += h * ek
        f = a * f_prev + (1.0 - a) * ek
        want.append(kp * ek + ki * integral + kd * (f - f_prev) / h)
        f_prev = f
    assert_close(run_compiled("nn_pid", prm, e, h), want, "nn_pid with zero network")
    # w = 0 alone silences the network whatever v and vv are
    prm.update({k: rng.uniform(-1, 1) for k in prm if k.startswith("v")})
    assert_close(run_compiled("nn_pid", prm, e, h), want, "nn_pid with w = 0")


def test_nn_pid_filter_is_exact_step_response():
    """The derivative filter is the exact discretization of N/(s+N): for a unit step of e at k = 0
    (e held on each interval at its newest sample) f(k) = 1 - exp(-N (k+1) h).
    """
    n, h = 250.0, H_STEP
    prm = {name: 0.0 for name in networks.NN_PID_PARAMS}
    prm.update(kd=1.0, n=n)
    spec = get_spec("nn_pid")
    p = np.array([prm[x] for x in spec.param_names])
    s = spec.init_state("zero")[0, :spec.n_state].copy()
    f_prev = 0.0
    for k in range(50):
        d = networks.nn_pid_step(p, s, 1.0, h)
        f = 1.0 - math.exp(-n * (k + 1) * h)
        assert d == pytest.approx((f - f_prev) / h, rel=1e-9, abs=1e-9)
        f_prev = f


def test_nn_pipd_output_feedback_makes_output_positional():
    """sum_j w_j vv_j4 = -1 (no layer-2 self-recurrence) turns the incremental output (eq. 98) into
    the positional T = sum_j w_j (feed-forward part of O2_j) -- the bounds' rationale.
    """
    prm = {name: 0.0 for name in networks.NN_PIPD_PARAMS}
    prm.update(kp1=8.0, kd=0.8, v11=1.0, v44=1.0, vv11=10.0, vv12=10.0,
               vv14=-0.05, vv24=-0.05, vv34=-0.05, vv44=-0.05, w1=5.0, w2=5.0, w3=5.0, w4=5.0)
    rng = np.random.default_rng(4)
    e = random_error(rng, 200)
    got = run_compiled("nn_pipd", prm, e, H_STEP)
    want = [5.0 * 10.0 * (h4(8.0 * e[k]) + h4(0.8 * (e[k] - (e[k - 1] if k else 0.0)) / H_STEP))
            for k in range(len(e))]
    assert_close(got, want, "nn_pipd positional")


@pytest.mark.parametrize("name", list(REFS))
def test_zero_initial_conditions(name):
    """The first step sees zero history: from a zero state, V(0) only depends on e(0), and a fresh
    zero state reproduces it after other steps (no hidden global state).
    """
    rng = np.random.default_rng(5)
    prm = params_in_bounds(name, rng)
    e = random_error(rng, 30)
    first = run_compiled(name, prm, e, H_STEP)
    again = run_compiled(name, prm, e[:1], H_STEP)
    assert first[0] == again[0]
    assert first[0] == pytest.approx(REFS[name](prm, e[:1], H_STEP)[0], rel=1e-12, abs=1e-12)


def test_activation_guard_never_overflows():
    """The activations clamp exp's argument: the pure-Python versions (math.exp raises
    OverflowError past ~709) return the saturation level; NaN propagates.
    """
    for fn, top in ((networks._h_pipd, 2.0), (networks._h_sig, 1.0)):
        py = fn.py_func
        assert py(-1e6) == -top and py(-800.0) == -top
        assert py(1e6) == top
        assert math.isnan(py(float("nan")))
        assert fn(-1e300) == -top and fn(1e300) == top
        for x in (-30.0, -1.0, 0.3, 12.0):  # the printed formulas
            want = (4.0 / (1.0 + math.exp(-x)) - 2.0 if top == 2.0
                    else 2.0 / (1.0 + math.exp(-x)) - 1.0)
            assert fn(x) == pytest.approx(want, abs=1e-15)


@pytest.mark.parametrize("name", list(REFS))
def test_step_never_raises_and_nan_propagates(name):
    rng = np.random.default_rng(6)
    spec = get_spec(name)
    b = default_bounds(spec)
    p = np.array([rng.uniform(b[n].lo, b[n].hi) for n in spec.param_names])
    s = spec.init_state()[0, :spec.n_state].copy()
    for e in (1e6, -1e300, 1e300):
        v = STEPS[name](p, s, e, H_STEP)
        assert isinstance(v, float)
    s = np.zeros(spec.n_state)
    assert math.isnan(STEPS[name](p, s, float("nan"), H_STEP))
    p[0] = float("nan")
    s = np.zeros(spec.n_state)
    assert math.isnan(STEPS[name](p, s, 0.1, H_STEP))


def test_registry_dispatch_uses_the_networks():
    """controller_step (the kernel every caller uses) gives the same V as the per-joint steps, for
    each NN controller and a different parameter set per joint.
    """
    rng = np.random.default_rng(8)
    for name in REFS:
        spec = get_spec(name)
        b = search_space(spec).bounds
        x = b[:, 0] + rng.random(spec.dim) * (b[:, 1] - b[:, 0])
        params = spec.pack(x)
        state = spec.init_state()
        own = spec.init_state()[:, :spec.n_state].copy()
        v = np.empty(3)
        for _ in range(50):
            e = rng.uniform(-0.1, 0.1, 3)
            controller_step(spec.cid, params, state, e, H_STEP, v)
            for j in range(3):
                want = STEPS[name](x[j * spec.n_params:(j + 1) * spec.n_params], own[j], e[j],
                                   H_STEP)
                # same code, compiled in another context: equal up to rounding (FMA contraction)
                assert v[j] == pytest.approx(want, rel=1e-13, abs=1e-13), f"{name} joint {j + 1}"


def test_parameter_tables():
    """Names lower-case and unique, bounds for exactly the parameters, counts as documented."""
    counts = {"pid": 4, "nn_pipd": 40, "nn_pid": 31, "elnn_pid": 48}
    states = {"pid": 3, "nn_pipd": 12, "nn_pid": 11, "elnn_pid": 15}
    for name, spec in CONTROLLERS.items():
        assert spec.n_params == counts[name] and spec.dim == 3 * counts[name]
        assert spec.n_state == states[name]
        assert len(set(spec.param_names)) == spec.n_params
        assert all(n == n.lower() for n in spec.param_names)
        assert set(default_bounds(spec)) == set(spec.param_names)
        for n, b in default_bounds(spec).items():
            assert b.lo < b.hi, f"{name}.{n}"
    assert P_MAX == 48 and S_MAX == 15
