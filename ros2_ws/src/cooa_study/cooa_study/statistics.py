"""Statistics over seeds: summaries, ranks, exact two-sided rank tests between controllers, Holm's correction.

* :func:`summarize` -- median and min-max of the per-seed values (a diverged episode is +inf: it counts,
  and ranks last).
* :func:`competition_ranks` -- 1 = lowest; ties share the lower rank; NaN gets no rank.
* :func:`mann_whitney` -- the two-sided Mann-Whitney U test with the EXACT null distribution
  (``scipy.stats.mannwhitneyu(method="exact")``) when the pooled sample has no ties; with ties, the
  exact permutation test of the same U statistic (every split of the pooled values enumerated,
  ``scipy.stats.permutation_test(..., n_resamples=inf)``), because scipy's exact U distribution
  assumes no ties. With 5 seeds per controller the smallest two-sided p is 2 / C(10, 5) = 0.0079.
* :func:`holm` -- Holm's step-down adjustment of a family of p-values (controls the family-wise error
  rate at alpha without assuming independence).
* :func:`pairwise_tests` -- every pair of controllers of one scenario, Holm-adjusted within that
  scenario (the family = the pairwise comparisons of one table), and which orderings are significant
  at ``alpha``.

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
    return Summary(float(np.median(a)), float(a.min()), float(a.max()), int(a.size), int(np.isinf(a).sum()))


def competition_ranks(values: dict) -> dict:
    """``{key: rank}``: 1 = lowest value, ties share the lower rank ("1224"), NaN/None -> None, +inf
    after every finite value."""
    keyed = {k: float(v) for k, v in values.items() if v is not None and not math.isnan(float(v))}
    return {k: (1 + sum(1 for w in keyed.values() if w < keyed[k]) if k in keyed else None) for k in values}


def ranks_per_seed(values: dict) -> dict:
    """``values`` = ``{controller: {seed: value}}`` -> ``{seed: {controller: rank}}`` over the controllers
    that have that seed (seed k of one controller is compared with seed k of the others)."""
    seeds = sorted({s for per in values.values() for s in per})
    return {s: competition_ranks({c: per[s] for c, per in values.items() if s in per}) for s in seeds}


@dataclass(frozen=True)
class TestResult:
    """A two-sided two-sample test of ``x`` against ``y``: ``u`` = Mann-Whitney U of x (the number of
    pairs with x_i > y_j, ties counted 1/2), the exact two-sided p, the method."""

    u: float
    pvalue: float
    method: str
    n_x: int
    n_y: int

    @property
    def u_y(self) -> float:
        return self.n_x * self.n_y - self.u


def u_statistic(x, y) -> float:
    """Mann-Whitney U of ``x``: #{(i, j): x_i > y_j} + 0.5 #{x_i == y_j} (inf compares as usual)."""
    x, y = np.asarray(x, float)[:, None], np.asarray(y, float)[None, :]
    return float((x > y).sum() + 0.5 * (x == y).sum())


def mann_whitney(x, y) -> TestResult:
    """Two-sided exact test of H0 "x and y come from the same distribution" (see the module
    docstring: exact U distribution without ties, exact permutation test of U with ties)."""
    from scipy import stats

    x = np.asarray([float(v) for v in x], float)
    y = np.asarray([float(v) for v in y], float)
    if np.isnan(x).any() or np.isnan(y).any():
        raise ValueError("mann_whitney: NaN values (missing results) cannot be tested")
    if x.size == 0 or y.size == 0:
        raise ValueError("mann_whitney: both samples need at least one value")
    u = u_statistic(x, y)
    pooled = np.concatenate([x, y])
    ties = np.unique(pooled).size < pooled.size
    if not ties:
        # scipy ranks with rankdata, which handles +inf; U of x is the same count
        res = stats.mannwhitneyu(_finite_proxy(x, pooled), _finite_proxy(y, pooled), alternative="two-sided",
                                 method="exact")
        return TestResult(u, float(res.pvalue), "Mann-Whitney U, exact", x.size, y.size)
    # ties: the exact permutation distribution of U (every split of the pooled values)
    return TestResult(u, exact_permutation_p(x, y), "exact permutation test of U (ties)", x.size, y.size)


def exact_permutation_p(x, y) -> float:
    """Two-sided exact permutation p of the U statistic: the share of the C(n_x + n_y, n_x) splits of
    the pooled values whose |U - n_x n_y / 2| is at least the observed one. Valid with ties."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    pooled = np.concatenate([x, y])
    n, k = pooled.size, x.size
    if math.comb(n, k) > 200_000:
        raise ValueError(f"exact permutation test: {math.comb(n, k)} splits is too many; use fewer seeds")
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
    paths need finite input)."""
    fin = pooled[np.isfinite(pooled)]
    top = (fin.max() if fin.size else 0.0)
    big = top + abs(top) + 1.0
    out = a.copy()
    out[np.isposinf(out)] = big
    return out


def holm(pvalues) -> list:
    """Holm-adjusted p-values, in the input order: sort ascending, p_(i) * (m - i + 1) (i from 1),
    running maximum, capped at 1."""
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
    medians tie), ``significant`` the Holm-adjusted p below alpha."""

    a: str
    b: str
    median_a: float
    median_b: float
    test: TestResult
    p_holm: float
    significant: bool
    better: str | None


def pairwise_tests(values: dict, alpha: float = ALPHA, controllers=None) -> list:
    """``values`` = ``{controller: [per-seed values]}``; every pair (in ``controllers`` order), tested
    with :func:`mann_whitney` and Holm-adjusted within this family."""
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
    """The smallest two-sided p an exact rank test can give for these sample sizes: 2 / C(n_x+n_y, n_x)."""
    return min(1.0, 2.0 / math.comb(n_x + n_y, n_x))


__all__ = ["Summary", "summarize", "competition_ranks", "ranks_per_seed", "TestResult", "u_statistic",
           "mann_whitney", "exact_permutation_p", "holm", "Pairwise", "pairwise_tests", "minimum_p", "ALPHA"]
