"""Tests of cooa_tuner.cooa (the Coot Optimization Algorithm). The whole file runs in a few
seconds.
"""
import pickle

import numpy as np
import pytest

from cooa_tuner.cooa import Coot, minimize


# ---------------------------------------------------------------------------- test functions
def sphere(X):
    return np.sum(X ** 2, axis=1)


def rastrigin(X):
    return 10.0 * X.shape[1] + np.sum(X ** 2 - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


SHIFT = np.array([1.5, -2.25, 3.0, 0.75, -1.0])


def shifted_sphere(X):
    """Optimum at SHIFT, away from the origin that eq. 130 (-gBest) biases the search toward."""
    return np.sum((X - SHIFT) ** 2, axis=1)


def shifted_positive(X):
    """Optimum at 3.21 in a box [0, 10] that does not contain -x*: eq. 130 trials get clipped at 0.
    """
    return np.sum((X - 3.21) ** 2, axis=1)


class Recorder:
    """A vectorized fun that records every batch it was given."""

    def __init__(self, fun):
        self.fun, self.batches = fun, []

    def __call__(self, X):
        self.batches.append(np.array(X, copy=True))
        return self.fun(X)

    @property
    def rows(self):
        return sum(b.shape[0] for b in self.batches)


# ---------------------------------------------------------------------------- optimization quality
# Thresholds come from our own runs with population 30, 100 iterations (3000 evaluations), dim 5,
# default options, numpy 2.4.6: over seeds 0..49 the final costs were
#   sphere      [-100, 100]^5 : median 9.9e-10, worst 1.3e-05
#   rastrigin   [-5.12,5.12]^5: median 5.7e-03, worst 4.2e+00
#   shifted     [-5, 5]^5     : median 3.0e-05, worst 2.2e-04
#   shifted_pos [0, 10]^5     : median 2.3e-05, worst 2.6e-04
# (for comparison, 3000 uniform random points give medians of about 730, 22, 2.0, 1.8). The
# test runs seeds 0..9 and asserts the median at 30-180x and the worst at 2.4-80x the values
# above (rastrigin's worst, 10, is the tightest: still half the random-search median), so it
# checks that the algorithm works, not one bit pattern.  The shifted functions end ~1e7x worse
# than a sphere at the origin in the same [-5, 5]^5 box (3e-5 vs 1e-12 median over 30 seeds): the
# origin bias of eq. 130 (-gBest).
QUALITY = [
    ("sphere", sphere, [(-100.0, 100.0)] * 5, 1e-7, 1e-3),
    ("rastrigin", rastrigin, [(-5.12, 5.12)] * 5, 1.0, 10.0),
    ("shifted", shifted_sphere, [(-5.0, 5.0)] * 5, 1e-3, 1e-2),
    ("shifted_pos", shifted_positive, [(0.0, 10.0)] * 5, 1e-3, 1e-2),
]


@pytest.mark.parametrize("name,fun,bounds,median_max,worst_max", QUALITY,
                         ids=[q[0] for q in QUALITY])
def test_quality_on_standard_functions(name, fun, bounds, median_max, worst_max):
    finals = np.array([minimize(fun, bounds, population=30, iterations=100, seed=s).fun
                       for s in range(10)])
    assert np.median(finals) < median_max, finals
    assert finals.max() < worst_max, finals


def test_shifted_sphere_finds_the_shift_not_the_origin():
    res = minimize(shifted_sphere, [(-5.0, 5.0)] * 5, population=30, iterations=100, seed=3)
    np.testing.assert_allclose(res.x, SHIFT, atol=0.05)


@pytest.mark.parametrize("options",
                         [dict(leader_selection="random"), dict(leader_evaluation="batch"),
                          dict(gbest_update="all"), dict(initial_groups="sorted"),
                          dict(reflection="center")],
                         ids=lambda o: "-".join(o.values()))
def test_variants_also_optimize(options):
    finals = [minimize(shifted_positive, [(0.0, 10.0)] * 5, population=30, iterations=100, seed=s,
                       **options).fun for s in range(5)]
    assert np.median(finals) < 1e-2, finals


# ---------------------------------------------------------------------------- a scalar reference
def _reference(fun, bounds, N, G, seed):
    """The authors' COOT.m loop, written one coot at a time and one evaluation at a time, but
    drawing its random numbers in the block order of cooa.py (default options). Agreement checks
    that the vectorized moves, the batched member evaluation and the swap order are the original's.
    """
    rng = np.random.default_rng(seed)
    b = np.asarray(bounds, float)
    lo, hi = b[:, 0], b[:, 1]
    d = lo.size
    NL = int(np.ceil(0.1 * N))
    NM = N - NL
    f1 = lambda x: float(fun(x[None, :])[0])  # noqa: E731
    P = lo + rng.random((N, d)) * (hi - lo)
    coot, leader = P[:NM].copy(), P[NM:].copy()
    coot_fit = np.array([f1(x) for x in coot])
    leader_fit = np.array([f1(x) for x in leader])
    allfit = np.r_[coot_fit, leader_fit]
    g, gf = P[np.argmin(allfit)].copy(), allfit.min()
    best = gf
    hist = [best]
    for l in range(2, G + 1):
        A, B = 1 - l / G, 2 - l / G
        scalar = rng.random(NM) < 0.5
        Ru, R1u = rng.random((NM, d)), rng.random((NM, d))
        ra, rb = rng.random(NM), rng.random(NM)
        Qu = rng.random((NM, d))
        for i in range(NM):  # 0-based i is the original's i-1
            R = -1 + 2 * (Ru[i, 0] if scalar[i] else Ru[i])
            R1 = R1u[i, 0] if scalar[i] else R1u[i]
            k = (i + 1) % NL  # 1 + mod(i, NL) in 1-based indices
            if ra[i] < 0.5:
                coot[i] = 2 * R1 * np.cos(2 * np.pi * R) * (leader[k] - coot[i]) + leader[k]
            elif rb[i] < 0.5 and i != 0:
                coot[i] = (coot[i] + coot[i - 1]) / 2
            else:
                Q = lo + Qu[i] * (hi - lo)
                coot[i] = coot[i] + A * R1 * (Q - coot[i])
            coot[i] = np.clip(coot[i], lo, hi)
        for i in range(NM):
            coot_fit[i] = f1(coot[i])
            best = min(best, coot_fit[i])
            k = (i + 1) % NL
            if coot_fit[i] < leader_fit[k]:
                t, tf = leader[k].copy(), leader_fit[k]
                leader[k], leader_fit[k] = coot[i], coot_fit[i]
                coot[i], coot_fit[i] = t, tf
        for m in range(NL):
            scalar = rng.random(1)[0] < 0.5
            Ru, R3u = rng.random((1, d))[0], rng.random((1, d))[0]
            R = -1 + 2 * (Ru[0] if scalar else Ru)
            R3 = R3u[0] if scalar else R3u
            if rng.random(1)[0] < 0.5:
                T = B * R3 * np.cos(2 * np.pi * R) * (g - leader[m]) + g
            else:
                T = B * R3 * np.cos(2 * np.pi * R) * (g - leader[m]) - g
            T = np.clip(T, lo, hi)
            tf = f1(T)
            best = min(best, tf)
            if gf > tf:
                leader[m], leader_fit[m] = g, gf
                g, gf = T, tf
        hist.append(best)
    return np.array(hist), g, gf


def test_matches_scalar_reference_of_the_original_loop():
    bounds = [(-5.0, 5.0)] * 4

    def fun(X):
        return np.sum((X - SHIFT[:4]) ** 2, axis=1)

    hist, g, gf = _reference(fun, bounds, 25, 12, seed=7)
    res = minimize(fun, bounds, population=25, iterations=12, seed=7)
    np.testing.assert_allclose(res.history, hist, rtol=1e-12, atol=0)
    np.testing.assert_allclose(res.gbest, g, rtol=1e-12, atol=0)
    assert res.gbest_fun == pytest.approx(gf, rel=1e-12)


# ---------------------------------------------------------------------------- determinism, resume
def test_same_seed_same_result_different_seed_different():
    kw = dict(population=20, iterations=40)
    a = minimize(rastrigin, [(-5.12, 5.12)] * 5, seed=123, **kw)
    b = minimize(rastrigin, [(-5.12, 5.12)] * 5, seed=123, **kw)
    c = minimize(rastrigin, [(-5.12, 5.12)] * 5, seed=124, **kw)
    assert np.array_equal(a.x, b.x) and a.fun == b.fun and np.array_equal(a.history, b.history)
    assert np.array_equal(a.leaders, b.leaders) and a.nfev == b.nfev
    assert not np.array_equal(a.x, c.x) and not np.array_equal(a.history, c.history)


@pytest.mark.parametrize("options",
                         [{}, dict(leader_evaluation="batch", leader_selection="random"),
                          dict(gbest_update="all", initial_groups="sorted", reflection="center")],
                         ids=["default", "batch-random", "all-sorted-center"])
def test_resume_from_checkpoint_equals_uninterrupted_run(options):
    kw = dict(population=20, iterations=30, seed=5, **options)
    bounds = [(0.0, 10.0)] * 5
    full = minimize(shifted_positive, bounds, **kw)

    saved = {}

    def stop_at_12(r):
        if r.nit == 12:
            saved["state"] = pickle.dumps(r.optimizer.get_state())  # as a tuner would checkpoint
            return True  # simulate the kill
        return False

    part = minimize(shifted_positive, bounds, callback=stop_at_12, **kw)
    assert part.nit == 12 and not part.success
    resumed = minimize(shifted_positive, bounds, state=pickle.loads(saved["state"]),
                       **{**kw, "seed": 999})  # the seed is ignored when resuming
    assert resumed.nit == full.nit == 30 and resumed.nfev == full.nfev
    assert np.array_equal(resumed.x, full.x) and resumed.fun == full.fun
    assert np.array_equal(resumed.history, full.history)
    assert (np.array_equal(resumed.leaders, full.leaders)
            and np.array_equal(resumed.members, full.members))


@pytest.mark.parametrize("leader_evaluation", ["sequential", "batch"])
def test_resume_mid_iteration_with_a_pending_batch(leader_evaluation):
    """Snapshot at every ask/tell point of one run (including with a batch asked but not told),
    restore each into a fresh optimizer and finish it: all end exactly where the original run ends.
    """
    bounds = [(-5.0, 5.0)] * 5
    kw = dict(population=12, iterations=6, seed=11, leader_evaluation=leader_evaluation)

    def finish(opt):
        while not opt.done:
            opt.tell(shifted_sphere(opt.ask()))
        return opt.result()

    opt = Coot(None, bounds, **kw)
    snapshots = []
    while not opt.done:
        snapshots.append(pickle.dumps(opt.get_state()))
        X = opt.ask()
        snapshots.append(pickle.dumps(opt.get_state()))  # pending, not yet told
        opt.tell(shifted_sphere(X))
    full = opt.result()
    for s in snapshots:
        r = finish(Coot.from_state(pickle.loads(s)))
        assert np.array_equal(r.x, full.x) and np.array_equal(r.history, full.history)
        assert r.nfev == full.nfev and np.array_equal(r.leaders, full.leaders)


def test_state_is_plain_and_holds_rng_state():
    opt = Coot(sphere, [(-1.0, 1.0)] * 3, population=10, iterations=5, seed=0)
    opt.step()
    st = opt.get_state()
    for key in ("members", "member_costs", "leaders", "leader_costs", "gbest",
                "gbest_cost", "nit", "rng"):
        assert key in st
    assert st["rng"]["state"] == opt.rng.bit_generator.state
    assert pickle.loads(pickle.dumps(st))["nit"] == 1
    st["members"][:] = 123.0  # a copy: mutating the snapshot does not touch the optimizer
    assert not np.any(opt.members == 123.0)


def test_set_state_rejects_other_configuration():
    st = Coot(sphere, [(-1.0, 1.0)] * 3, population=10, iterations=5, seed=0).get_state()
    with pytest.raises(ValueError, match="population"):
        Coot(sphere, [(-1.0, 1.0)] * 3, population=11, iterations=5).set_state(st)
    with pytest.raises(ValueError, match="bounds"):
        Coot(sphere, [(-2.0, 1.0)] * 3, population=10, iterations=5).set_state(st)
    with pytest.raises(ValueError, match="leader_selection"):
        Coot(sphere, [(-1.0, 1.0)] * 3, population=10, iterations=5,
             leader_selection="random").set_state(st)
    with pytest.raises(ValueError):
        Coot(sphere, [(-1.0, 1.0)] * 3, population=10, iterations=5).set_state({"version": -1})


# ---------------------------------------------------------------------------- bookkeeping
@pytest.mark.parametrize("leader_evaluation", ["sequential", "batch"])
def test_bounds_respected_by_every_evaluated_point(leader_evaluation):
    # A box that excludes the origin (so -gBest of eq. 130 is clipped), with one fixed dimension.
    bounds = np.array([(1.0, 3.0), (-4.0, -2.0), (0.5, 0.5), (10.0, 20.0), (-1e-3, 1e-3)])
    rec = Recorder(sphere)
    res = minimize(rec, bounds, population=20, iterations=40, seed=2,
                   leader_evaluation=leader_evaluation)
    X = np.concatenate(rec.batches)
    assert np.all(X >= bounds[:, 0]) and np.all(X <= bounds[:, 1])
    assert np.all(X[:, 2] == 0.5)
    # The optimum in that box is its corner nearest to 0.
    np.testing.assert_allclose(res.x[:4], [1.0, -2.0, 0.5, 10.0], atol=1e-6)


@pytest.mark.parametrize("leader_evaluation", ["sequential", "batch"])
def test_nfev_counts_rows_and_batches_are_whole_groups(leader_evaluation):
    rec = Recorder(sphere)
    N, G = 30, 7
    res = minimize(rec, [(-1.0, 1.0)] * 4, population=N, iterations=G, seed=0,
                   leader_evaluation=leader_evaluation)
    NL, NM = 3, 27  # ceil(0.1 * 30)
    assert res.nfev == N * G
    sizes = [b.shape[0] for b in rec.batches]
    assert sizes[0] == N
    if leader_evaluation == "batch":
        assert rec.rows == N * G
        assert sizes == [N] + [NM, NL] * (G - 1)
    else:
        # speculative: every remaining leader's trial in one batch, again
        # after each improvement of g
        assert rec.rows == res.nfev_total >= res.nfev
        iterations, cur = [], None
        for b in sizes[1:]:
            if b == NM:
                cur = []
                iterations.append(cur)
            else:
                cur.append(b)
        assert len(iterations) == G - 1
        for leader_batches in iterations:
            # the first batch holds every leader; each later one the leaders after an improvement
            assert leader_batches[0] == NL and 1 <= len(leader_batches) <= NL
            assert all(later < earlier
                       for earlier, later in zip(leader_batches, leader_batches[1:]))
        assert len(sizes) < 1 + (G - 1) * (1 + NL)      # fewer calls than one trial at a time
    assert all(b.dtype == np.float64 and b.flags.c_contiguous for b in rec.batches)


def test_history_monotone_and_result_consistent():
    res = minimize(rastrigin, [(-5.12, 5.12)] * 5, population=20, iterations=50, seed=4)
    h = res.history
    assert h.shape == (50,) and res.nit == 50 and res.success
    assert np.all(np.diff(h) <= 0)
    assert h[-1] == res.fun == rastrigin(res.x[None])[0]
    assert res.fun <= res.gbest_fun  # the result is the best point ever evaluated


def test_leader_index_rule_and_random_selection():
    opt = Coot(None, [(-1.0, 1.0)] * 2, population=100, iterations=3, seed=0)
    opt.tell(sphere(opt.ask()))
    opt.ask()
    assert opt.n_leaders == 10
    # member i (1-based) follows leader 1 + mod(i, 10) (1-based), i.e. 0-based (i mod 10)
    assert np.array_equal(opt._pending_leader_of, np.arange(1, 91) % 10)
    rnd = Coot(None, [(-1.0, 1.0)] * 2, population=100, iterations=3, seed=0,
               leader_selection="random")
    rnd.tell(sphere(rnd.ask()))
    rnd.ask()
    k = rnd._pending_leader_of
    assert k.min() >= 0 and k.max() <= 9 and not np.array_equal(k, np.arange(1, 91) % 10)


def test_x0_is_evaluated_first():
    res = minimize(shifted_sphere, [(-5.0, 5.0)] * 5, population=10,
                   iterations=3, seed=0, x0=SHIFT)
    assert res.history[0] == 0.0 and res.fun == 0.0 and np.array_equal(res.x, SHIFT)


def test_callback_every_iteration_and_stop():
    seen = []
    minimize(sphere, [(-1.0, 1.0)] * 2, population=10, iterations=8, seed=0,
             callback=lambda r: seen.append(r.nit))
    assert seen == list(range(1, 9))

    def stop(r):
        if r.nit == 3:
            raise StopIteration

    res = minimize(sphere, [(-1.0, 1.0)] * 2, population=10, iterations=8, seed=0, callback=stop)
    assert res.nit == 3 and not res.success and "callback" in res.message and res.nfev == 30


def test_small_population_and_single_iteration():
    res = minimize(sphere, [(-1.0, 1.0)] * 3, population=2, iterations=20, seed=0)
    assert res.nfev == 40 and res.success and np.isfinite(res.fun)
    one = minimize(sphere, [(-1.0, 1.0)] * 3, population=7, iterations=1, seed=0)
    assert one.nfev == 7 and one.nit == 1 and one.history.shape == (1,)


# ---------------------------------------------------------------------------- non-finite costs
def test_non_finite_costs_are_worst():
    def diverging(X):
        c = sphere(X - 0.5)
        c[X[:, 0] > 1.0] = np.nan
        c[X[:, 1] > 1.0] = np.inf
        c[X[:, 2] > 1.0] = -np.inf  # a bogus -inf counts as worst too, never as best
        return c

    rec = Recorder(diverging)
    res = minimize(rec, [(-3.0, 3.0)] * 3, population=20, iterations=40, seed=1)
    X = np.concatenate(rec.batches)
    assert np.any(X[:, 0] > 1.0) and np.any(X[:, 2] > 1.0)  # the bad region was visited
    assert res.success and np.isfinite(res.fun) and np.all(np.isfinite(res.history))
    assert np.all(res.x <= 1.0) and res.fun < 1e-2


def test_all_costs_non_finite_does_not_crash():
    res = minimize(lambda X: np.full(X.shape[0], np.nan), [(2.0, 3.0)] * 2,
                   population=10, iterations=5, seed=0)
    assert not res.success and res.fun == np.inf and "finite" in res.message
    assert np.all((res.x >= 2.0) & (res.x <= 3.0))


# ---------------------------------------------------------------------------- input validation
@pytest.mark.parametrize("bounds", [
    [(0.0, 1.0, 2.0)], [0.0, 1.0], [], [[(0.0, 1.0)]], [(1.0, 0.0)], [(0.0, np.inf)],
    [(np.nan, 1.0)], [("a", "b")],
], ids=["3cols", "1d", "empty", "3d", "lo>hi", "inf", "nan", "text"])
def test_bad_bounds(bounds):
    with pytest.raises(ValueError):
        minimize(sphere, bounds, population=5, iterations=2)


@pytest.mark.parametrize("kwargs", [
    dict(population=1), dict(population=0), dict(population=2.5), dict(population=True),
    dict(iterations=0), dict(iterations=-3), dict(leader_fraction=0.0), dict(leader_fraction=1.0),
    dict(leader_selection="best"), dict(leader_evaluation="parallel"), dict(gbest_update="x"),
    dict(reflection="mirror"), dict(initial_groups="x"), dict(x0=[5.0, 0.0]),
    dict(x0=[0.0, 0.0, 0.0]),
])
def test_bad_parameters(kwargs):
    with pytest.raises(ValueError):
        minimize(sphere, [(-1.0, 1.0)] * 2, **{"population": 5, "iterations": 2, **kwargs})


@pytest.mark.parametrize("fun", [
    lambda X: sphere(X)[:-1],                        # one cost too few
    lambda X: np.r_[sphere(X), 1.0],                 # one too many
    lambda X: np.c_[sphere(X), sphere(X)],           # (n, 2)
    lambda X: float(sphere(X).sum()),                # a scalar for several rows
    lambda X: [None] * X.shape[0],                   # not numbers
], ids=["few", "many", "2cols", "scalar", "none"])
def test_fun_returning_wrong_costs(fun):
    with pytest.raises(ValueError, match="cost"):
        minimize(fun, [(-1.0, 1.0)] * 2, population=5, iterations=2)


def test_ask_tell_misuse():
    opt = Coot(None, [(-1.0, 1.0)] * 2, population=5, iterations=1)
    with pytest.raises(RuntimeError):
        opt.tell([1.0] * 5)
    with pytest.raises(RuntimeError):
        opt.step()  # no fun
    X = opt.ask()
    assert np.array_equal(opt.ask(), X)  # ask() again before tell() gives the same batch
    opt.tell(sphere(X))
    assert opt.done
    with pytest.raises(RuntimeError):
        opt.ask()


# The compare_optimizers smoke test moved with the tool to
# ros2_ws/src/cooa_study/test/test_compare_optimizers.py.
