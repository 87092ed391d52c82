"""Statistics over seeds: summaries, ranks, exact two-sided rank tests, Holm's correction, shifts.

* :func:`summarize` -- median and min-max of the per-seed values (a diverged episode is +inf: it
  counts, and ranks last).
* :func:`competition_ranks` -- 1 = lowest; ties share the lower rank; NaN gets no rank.
* :func:`mann_whitney` -- the two-sided Mann-Whitney U test with the EXACT null distribution
  (``scipy.stats.mannwhitneyu(method="exact")``) when the pooled sample has no ties; with ties, the
  exact permutation test of the same U statistic (every split of the pooled values enumerated,
  ``scipy.stats.permutation_test(..., n_resamples=inf)``), because scipy's exact U distribution
  assumes no ties. With 5 seeds per controller the smallest two-sided p is 2 / C(10, 5) = 0.0079.
* :func:`holm` -- Holm's step-down adjustment of a family of p-values (controls the family-wise
  error rate at alpha without assuming independence).
* :func:`pairwise_tests` -- every pair of controllers of one scenario, Holm-adjusted within that
  scenario (the family = the pairwise comparisons of one table), and which orderings are
  significant at ``alpha``.
* :func:`exact_rank_p` / :func:`mann_whitney_exact` -- the same exact permutation p of U (midranks
  for ties) computed by counting rank sums (dynamic programming) instead of enumerating the splits:
  identical values, fast enough for 10 against 10 seeds with ties.
* :func:`hodges_lehmann` / :func:`log10_shift` -- the Hodges-Lehmann shift (median of the n m
  pairwise differences x_i - y_j) with its exact distribution-free confidence interval (sorted
  differences D_(c+1) .. D_(nm-c), c from the null distribution of U: :func:`hl_rank_c`).

Pure numpy/scipy; no rclpy.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

ALPHA = 0.05


@dataclass(frozen=True)
class Summary:
    """Median and range over seeds; ``n`` values, ``n_inf`` of them +inf (diverged)."""

    median: float
    lo: float
    hi: float
    n: int
    n_inf: int = 0

    @property
    def empty(self) -> bool:
        return self.n == 0


def summarize(values) -> Summary:
    """Median and min-max of ``values`` (NaN = missing, dropped; +inf kept)."""
    a = np.asarray([float(v) for v in values], dtype=float)
    a = a[~np.isnan(a)]
    if a.size == 0:
        return Summary(math.nan, math.nan, math.nan, 0, 0)
    return Summary(float(np.median(a)), float(a.min()), float(a.max()), int(a.size),
                   int(np.isinf(a).sum()))


def competition_ranks(values: dict) -> dict:
    """``{key: rank}``: 1 = lowest value, ties share the lower rank ("1224"), NaN/None -> None,
    +inf after every finite value.
    """
    keyed = {k: float(v) for k, v in values.items() if v is not None and not math.isnan(float(v))}
    return {k: (1 + sum(1 for w in keyed.values() if w < keyed[k]) if k in keyed else None)
            for k in values}


def ranks_per_seed(values: dict) -> dict:
    """``values`` = ``{controller: {seed: value}}`` -> ``{seed: {controller: rank}}`` over the
    controllers that have that seed (seed k of one controller is compared with seed k of the
    others).
    """
    seeds = sorted({s for per in values.values() for s in per})
    return {s: competition_ranks({c: per[s] for c, per in values.items() if s in per})
            for s in seeds}


@dataclass(frozen=True)
class TestResult:
    """A two-sided two-sample test of ``x`` against ``y``: ``u`` = Mann-Whitney U of x (the
    number of pairs with x_i > y_j, ties counted 1/2), the exact two-sided p, the method.
    """

    u: float
    pvalue: float
    method: str
    n_x: int
    n_y: int

    @property
    def u_y(self) -> float:
        return self.n_x * self.n_y - self.u


def u_statistic(x, y) -> float:
    """Mann-Whitney U of ``x``: #{(i, j): x_i > y_j} + 0.5 #{x_i == y_j} (inf compares as
    usual).
    """
    x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
    return float((x > y).sum() + 0.5 * (x == y).sum())


def mann_whitney(x, y) -> TestResult:
    """Two-sided exact test of H0 "x and y come from the same distribution" (see the module
    docstring: exact U distribution without ties, exact permutation test of U with ties).
    """
    from scipy import stats

    x, y = _samples(x, y, "mann_whitney")
    u = u_statistic(x, y)
    pooled = np.concatenate([x, y])
    ties = np.unique(pooled).size < pooled.size
    if not ties:
        # scipy ranks with rankdata, which handles +inf; U of x is the same count
        res = stats.mannwhitneyu(_finite_proxy(x, pooled), _finite_proxy(y, pooled),
                                 alternative="two-sided", method="exact")
        return TestResult(u, float(res.pvalue), "Mann-Whitney U, exact", x.size, y.size)
    # ties: the exact permutation distribution of U (every split of the pooled values)
    return TestResult(u, exact_permutation_p(x, y), "exact permutation test of U (ties)", x.size,
                      y.size)


def exact_permutation_p(x, y) -> float:
    """Two-sided exact permutation p of the U statistic: the share of the C(n_x + n_y, n_x) splits
    of the pooled values whose |U - n_x n_y / 2| is at least the observed one. Valid with ties.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    pooled = np.concatenate([x, y])
    n, k = pooled.size, x.size
    if math.comb(n, k) > 200_000:
        raise ValueError(f"exact permutation test: {math.comb(n, k)} splits is too many; "
                         "use fewer seeds")
    mean = k * (n - k) / 2.0
    obs = abs(u_statistic(x, y) - mean)
    idx = np.arange(n)
    hits = total = 0
    for sel in itertools.combinations(range(n), k):
        mask = np.zeros(n, bool)
        mask[list(sel)] = True
        total += 1
        if abs(u_statistic(pooled[mask], pooled[idx[~mask]]) - mean) >= obs - 1e-9:
            hits += 1
    return hits / total


def _finite_proxy(a, pooled):
    """+inf replaced by a common value above every finite value (ranks unchanged; scipy's exact
    paths need finite input).
    """
    fin = pooled[np.isfinite(pooled)]
    top = (fin.max() if fin.size else 0.0)
    big = top + abs(top) + 1.0
    out = a.copy()
    out[np.isposinf(out)] = big
    return out


def holm(pvalues) -> list:
    """Holm-adjusted p-values, in the input order: sort ascending, p_(i) * (m - i + 1) (i from 1),
    running maximum, capped at 1.
    """
    p = np.asarray(list(pvalues), float)
    m = p.size
    if m == 0:
        return []
    order = np.argsort(p, kind="stable")
    adj = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, p[i] * (m - rank)))
        adj[i] = running
    return adj.tolist()


@dataclass(frozen=True)
class Pairwise:
    """One pair of one scenario: ``better`` is the controller with the lower median (None when the
    medians tie), ``significant`` the Holm-adjusted p below alpha.
    """

    a: str
    b: str
    median_a: float
    median_b: float
    test: TestResult
    p_holm: float
    significant: bool
    better: str | None


def pairwise_tests(values: dict, alpha: float = ALPHA, controllers=None) -> list:
    """``values`` = ``{controller: [per-seed values]}``; every pair (in ``controllers`` order),
    tested with :func:`mann_whitney` and Holm-adjusted within this family.
    """
    names = [c for c in (controllers or values) if c in values and len(values[c])]
    pairs = list(itertools.combinations(names, 2))
    tests = [mann_whitney(values[a], values[b]) for a, b in pairs]
    adj = holm([t.pvalue for t in tests])
    out = []
    for (a, b), t, pa in zip(pairs, tests, adj):
        ma, mb = float(np.median(values[a])), float(np.median(values[b]))
        better = a if ma < mb else b if mb < ma else None
        out.append(Pairwise(a, b, ma, mb, t, pa, pa < alpha, better))
    return out


def minimum_p(n_x: int, n_y: int) -> float:
    """The smallest two-sided p of an exact rank test for these sizes: 2 / C(n_x + n_y, n_x)."""
    return min(1.0, 2.0 / math.comb(n_x + n_y, n_x))


# ----------------------------------------------------------------------------------------------
# Exact rank-sum counting, the Hodges-Lehmann shift and its confidence interval
# ----------------------------------------------------------------------------------------------

def rank_sum_counts(ranks2, k: int) -> np.ndarray:
    """``counts[s]`` = the number of size-``k`` subsets of ``ranks2`` (integers: twice the
    midranks) whose sum is ``s`` (dynamic programming over the items; exact integers).
    """
    r = [int(v) for v in ranks2]
    if not 0 <= k <= len(r):
        raise ValueError(f"rank_sum_counts: subset size {k} of {len(r)} items")
    if math.comb(len(r), k) >= 2 ** 62:
        raise ValueError(f"rank_sum_counts: C({len(r)}, {k}) subsets overflow the counts")
    top = sum(sorted(r)[len(r) - k:]) if k else 0
    counts = np.zeros((k + 1, top + 1), dtype=np.int64)
    counts[0, 0] = 1
    for i, v in enumerate(r):
        for j in range(min(i + 1, k), 0, -1):
            counts[j, v:] += counts[j - 1, : top + 1 - v]
    return counts[k]


def _midranks2(x, y):
    """Twice the midranks of the pooled sample (integers; +inf ranks last, ties share)."""
    from scipy.stats import rankdata

    pooled = np.concatenate([x, y])
    return np.rint(2.0 * rankdata(pooled, method="average")).astype(np.int64)


def exact_rank_p(x, y) -> float:
    """Two-sided exact permutation p of U with midranks: the share of the C(n, k) splits whose
    |U - k (n - k) / 2| is at least the observed one (as :func:`exact_permutation_p`, counted by
    rank sums: U = R_x - k (k + 1) / 2, compared in exact integers).
    """
    x, y = _samples(x, y)
    r2 = _midranks2(x, y)
    k, n = x.size, x.size + y.size
    counts = rank_sum_counts(r2, k)
    dev = np.abs(np.arange(counts.size) - k * (n + 1))      # |2 R - k (n + 1)| = 2 |U - mean|
    obs = abs(int(r2[:k].sum()) - k * (n + 1))
    return float(counts[dev >= obs].sum() / math.comb(n, k))


def mann_whitney_exact(x, y) -> TestResult:
    """The two-sided exact test of :func:`mann_whitney`, always by :func:`exact_rank_p` (the same
    p with or without ties).
    """
    x, y = _samples(x, y)
    return TestResult(u_statistic(x, y), exact_rank_p(x, y),
                      "exact Mann-Whitney U (permutation distribution, midranks)", x.size, y.size)


def _samples(x, y, name: str = "rank test"):
    """Both samples as float arrays; NaN (a missing result) or an empty sample is refused."""
    x = np.asarray([float(v) for v in x], float)
    y = np.asarray([float(v) for v in y], float)
    if np.isnan(x).any() or np.isnan(y).any():
        raise ValueError(f"{name}: NaN values (missing results) cannot be tested")
    if x.size == 0 or y.size == 0:
        raise ValueError(f"{name}: both samples need at least one value")
    return x, y


def u_null_cdf(n_x: int, n_y: int) -> np.ndarray:
    """``cdf[u]`` = P(U <= u) under H0 without ties, u = 0 .. n_x n_y (exact counts / C(n, k))."""
    counts = rank_sum_counts(2 * np.arange(1, n_x + n_y + 1), n_x)
    base = n_x * (n_x + 1)                                  # 2 R_min: U = (2R - base) / 2
    per_u = counts[base::2][: n_x * n_y + 1]
    return np.cumsum(per_u) / math.comb(n_x + n_y, n_x)


def hl_rank_c(n_x: int, n_y: int, alpha: float = ALPHA) -> int:
    """The largest c with P(U <= c) <= alpha / 2 under H0 (-1 when even U = 0 is more likely)."""
    cdf = u_null_cdf(n_x, n_y)
    ok = np.nonzero(cdf <= alpha / 2 + 1e-12)[0]
    return int(ok[-1]) if ok.size else -1


def pairwise_differences(x, y) -> np.ndarray:
    """All n m differences x_i - y_j, sorted; inf - inf (both diverged) counts as 0."""
    x, y = _samples(x, y)
    with np.errstate(invalid="ignore"):
        d = x[:, None] - y[None, :]
    same_inf = np.isinf(x)[:, None] & (x[:, None] == y[None, :])
    d[same_inf] = 0.0
    return np.sort(d.ravel())


@dataclass(frozen=True)
class Shift:
    """The Hodges-Lehmann shift of x against y (``estimate``: the median pairwise difference) and
    its exact distribution-free interval [``lo``, ``hi``] = [D_(c+1), D_(nm-c)] of confidence
    ``confidence`` = 1 - 2 P(U <= c) >= 1 - alpha. On log10 values, ``ratio`` = 10^shift.
    """

    estimate: float
    lo: float
    hi: float
    c: int
    confidence: float
    n_x: int
    n_y: int

    @property
    def ratio(self) -> float:
        return _pow10(self.estimate)

    @property
    def ratio_lo(self) -> float:
        return _pow10(self.lo)

    @property
    def ratio_hi(self) -> float:
        return _pow10(self.hi)

    def within(self, band: float) -> bool:
        """The whole interval strictly inside (-band, +band)."""
        return bool(-band < self.lo and self.hi < band)


def _pow10(v: float) -> float:
    if math.isnan(v):
        return math.nan
    if v > 308:
        return math.inf
    return 10.0 ** v


def _median_sorted(d: np.ndarray) -> float:
    n = d.size
    if n % 2:
        return float(d[n // 2])
    a, b = float(d[n // 2 - 1]), float(d[n // 2])
    if a == b:
        return a
    if math.isinf(a) and math.isinf(b):
        return math.nan                                     # -inf and +inf: undefined
    return (a + b) / 2.0


def hodges_lehmann(x, y, alpha: float = ALPHA) -> Shift:
    """The Hodges-Lehmann shift of ``x`` against ``y`` with its exact 1 - alpha interval (see
    :class:`Shift`; c by :func:`hl_rank_c`; c = -1 gives (-inf, inf)).
    """
    x, y = _samples(x, y)
    d = pairwise_differences(x, y)
    n_x, n_y = x.size, y.size
    c = hl_rank_c(n_x, n_y, alpha)
    if c < 0:
        lo, hi, conf = -math.inf, math.inf, 1.0
    else:
        lo, hi = float(d[c]), float(d[d.size - c - 1])
        conf = float(1.0 - 2.0 * u_null_cdf(n_x, n_y)[c])
    return Shift(_median_sorted(d), lo, hi, c, conf, n_x, n_y)


def log10_shift(x, y, alpha: float = ALPHA) -> Shift:
    """:func:`hodges_lehmann` on log10 of positive endpoints (+inf stays +inf, 0 gives -inf)."""
    lx, ly = _log10(x, "x"), _log10(y, "y")
    return hodges_lehmann(lx, ly, alpha)


def _log10(values, name):
    a = np.asarray([float(v) for v in values], float)
    if (a < 0).any():
        raise ValueError(f"log10_shift: negative values in {name}: {a[a < 0].tolist()}")
    with np.errstate(divide="ignore"):
        return np.log10(a)


__all__ = ["Summary", "summarize", "competition_ranks", "ranks_per_seed", "TestResult",
           "u_statistic", "mann_whitney", "exact_permutation_p", "holm", "Pairwise",
           "pairwise_tests", "minimum_p", "ALPHA",
           "rank_sum_counts", "exact_rank_p", "mann_whitney_exact", "u_null_cdf", "hl_rank_c",
           "pairwise_differences", "Shift", "hodges_lehmann", "log10_shift"]
