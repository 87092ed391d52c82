"""The Hodges-Lehmann shift, its exact interval and the rank-sum p against hand-checked cases and
brute force (every split enumerated, every pairwise difference listed by loops).
"""
import itertools
import math
import statistics as pystats

import numpy as np
import pytest

from cooa_study import statistics as st


def brute_u_cdf(n, m):
    """P(U <= u) by enumerating every split of 1..n+m (no ties)."""
    counts = np.zeros(n * m + 1)
    for sel in itertools.combinations(range(1, n + m + 1), n):
        counts[sum(sel) - n * (n + 1) // 2] += 1
    return np.cumsum(counts) / math.comb(n + m, n)


def brute_c(n, m, alpha=0.05):
    cdf = brute_u_cdf(n, m)
    return max([u for u in range(n * m + 1) if cdf[u] <= alpha / 2], default=-1)


def brute_hl(x, y, alpha=0.05):
    """(median, lo, hi) from a list of every difference, inf - inf = 0."""
    d = []
    for a in x:
        for b in y:
            d.append(0.0 if (math.isinf(a) and a == b) else a - b)
    d.sort()
    c = brute_c(len(x), len(y), alpha)
    lo, hi = (-math.inf, math.inf) if c < 0 else (d[c], d[len(d) - c - 1])
    return pystats.median(d), lo, hi


def test_c_by_hand_and_by_enumeration():
    # n = m = 10: the two-sided 5 % critical value of U is 23 (tables of the Mann-Whitney U)
    assert st.hl_rank_c(10, 10) == 23
    # n = m = 5: counts of U = 0..4 are 1, 1, 2, 3, 5 of 252 -> P(U <= 2) = 4/252 <= 0.025 < 7/252
    assert st.hl_rank_c(5, 5) == 2
    # n = m = 4: P(U = 0) = 1/70 = 0.014, P(U <= 1) = 2/70 = 0.029 -> c = 0 (CI = [min, max])
    assert st.hl_rank_c(4, 4) == 0
    # n = m = 3: P(U = 0) = 1/20 = 0.05 > 0.025 -> no c: the interval is unbounded
    assert st.hl_rank_c(3, 3) == -1
    for n, m in [(4, 6), (5, 7), (3, 8), (6, 6), (2, 9)]:
        assert st.hl_rank_c(n, m) == brute_c(n, m)
        assert st.u_null_cdf(n, m) == pytest.approx(brute_u_cdf(n, m))
    # 10 x 10: P(U <= 23) = 3996 / C(20, 10) = 0.0216 <= 0.025 < P(U <= 24) = 4843 / 184756;
    # the interval's confidence 1 - 2 x 3996 / 184756 = 0.9567
    cdf = st.u_null_cdf(10, 10) * math.comb(20, 10)
    assert (round(cdf[23]), round(cdf[24])) == (3996, 4843)
    conf = st.hodges_lehmann(range(10), range(10)).confidence
    assert conf == pytest.approx(1 - 2 * 3996 / 184756)


def test_hodges_lehmann_small_cases_by_hand():
    sh = st.hodges_lehmann([1, 2, 3], [0, 0, 0])   # differences 1,1,1,2,2,2,3,3,3
    assert (sh.estimate, sh.lo, sh.hi, sh.c) == (2.0, -math.inf, math.inf, -1)
    # 4 x 4: differences 1..4 four times each; median = (2 + 3) / 2; c = 0 -> [D_1, D_16]
    sh = st.hodges_lehmann([1, 2, 3, 4], [0, 0, 0, 0])
    assert (sh.estimate, sh.lo, sh.hi) == (2.5, 1.0, 4.0)
    assert sh.confidence == pytest.approx(1 - 2 / 70)
    # 5 x 5, y = x + 10: every difference is (i - j) - 10, c = 2 -> D_3 = -13, D_23 = -7
    x = [0, 1, 2, 3, 4]
    sh = st.hodges_lehmann(x, [v + 10 for v in x])
    assert (sh.estimate, sh.lo, sh.hi) == (-10.0, -13.0, -7.0)


def test_infinite_values_follow_the_convention():
    # 1 - inf = -inf, 1 - 2 = -1, inf - inf = 0, inf - 2 = +inf; median (-1 + 0) / 2
    d = st.pairwise_differences([1, math.inf], [math.inf, 2])
    assert d.tolist() == [-math.inf, -1.0, 0.0, math.inf]
    assert st.hodges_lehmann([1, math.inf], [math.inf, 2]).estimate == -0.5
    # every seed of y diverged: every difference -inf, the ratio 0
    sh = st.log10_shift([1e-5] * 4, [math.inf] * 4)
    assert (sh.estimate, sh.lo, sh.hi, sh.ratio) == (-math.inf, -math.inf, -math.inf, 0.0)
    # both all diverged: no difference
    assert st.log10_shift([math.inf] * 3, [math.inf] * 3).estimate == 0.0


@pytest.mark.parametrize("seed", range(6))
def test_hodges_lehmann_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(3, 9)), int(rng.integers(3, 9))
    x = rng.integers(0, 6, n).astype(float)            # ties on purpose
    y = rng.integers(0, 6, m).astype(float) + 0.5 * (seed % 2)
    if seed >= 3:
        x[0], y[-1] = math.inf, math.inf                # diverged seeds
    sh = st.hodges_lehmann(x, y)
    med, lo, hi = brute_hl(list(x), list(y))
    assert (sh.lo, sh.hi) == (lo, hi)
    assert sh.estimate == med or (math.isnan(med) and math.isnan(sh.estimate))


def test_interval_inverts_the_rank_test():
    # Without ties, shifting x by d just outside [lo, hi] makes the exact two-sided test reject at
    # 5 %, just inside it does not (the interval is the set of shifts the test accepts).
    rng = np.random.default_rng(11)
    x, y = rng.normal(0.3, 1, 10), rng.normal(0, 1, 10)
    sh = st.hodges_lehmann(x, y)
    eps = 1e-9
    for edge, out_, in_ in ((sh.hi, +eps, -eps), (sh.lo, -eps, +eps)):
        assert st.mann_whitney(x - (edge + out_), y).pvalue <= 0.05
        assert st.mann_whitney(x - (edge + in_), y).pvalue > 0.05


def test_log10_shift_ratio_and_equivalence():
    y = np.array([1.0, 2.0, 3.0, 4.0, 5.0]) * 1e-5
    sh = st.log10_shift(10 * y, y)
    assert sh.estimate == pytest.approx(1.0) and sh.ratio == pytest.approx(10.0)
    assert sh.ratio_lo <= 10 <= sh.ratio_hi
    band = math.log10(1.1)
    k = np.arange(10)
    narrow = 10 ** (0.004 * k)                          # the interval is +-0.012 around the shift
    same = st.log10_shift(narrow, narrow)
    assert (same.lo, same.hi) == pytest.approx((-0.012, 0.012)) and same.within(band)
    off = st.log10_shift(narrow * 10 ** 0.035, narrow)  # 0.035 + 0.012 > 0.0414: not inside
    assert off.lo == pytest.approx(0.023) and not off.within(band)
    with pytest.raises(ValueError, match="negative"):
        st.log10_shift([-1.0, 1.0], [1.0, 2.0])


@pytest.mark.parametrize("seed", range(5))
def test_rank_sum_p_equals_the_enumeration(seed):
    rng = np.random.default_rng(100 + seed)
    n, m = int(rng.integers(2, 7)), int(rng.integers(2, 7))
    x = rng.integers(0, 4, n).astype(float)
    y = rng.integers(1, 5, m).astype(float)
    if seed % 2:
        x[0] = y[0] = math.inf
    assert st.exact_rank_p(x, y) == pytest.approx(st.exact_permutation_p(x, y), abs=1e-12)
    assert st.mann_whitney_exact(x, y).u == st.u_statistic(x, y)
    # without ties: scipy's exact distribution
    a, b = rng.random(n), rng.random(m) + 0.1
    assert st.exact_rank_p(a, b) == pytest.approx(st.mann_whitney(a, b).pvalue, abs=1e-12)


def test_rank_sum_p_ten_against_ten_with_ties():
    # complete separation with a tie at the top (diverged seeds on one side): 2 / C(20, 10)
    x = list(range(10))
    y = [100.0] * 6 + [math.inf] * 4
    assert st.exact_rank_p(x, y) == pytest.approx(2 / math.comb(20, 10))
    # all twenty equal: p = 1
    assert st.exact_rank_p([1.0] * 10, [1.0] * 10) == 1.0
    # 8 against 8 with ties: the enumeration (12870 splits) agrees
    rng = np.random.default_rng(5)
    a, b = rng.integers(0, 5, 8).astype(float), rng.integers(1, 6, 8).astype(float)
    assert st.exact_rank_p(a, b) == pytest.approx(st.exact_permutation_p(a, b), abs=1e-12)
