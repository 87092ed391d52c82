"""manipulator_sim.vecmath against independent references: mpmath at 200 bits (the exact value,
rounded once) and CPython's math module (glibc's libm); the NumPy path against the
compiled one; and the property the module exists for: a lane loop that calls it compiles
to SIMD code without calls.

Errors are in ulp of the exact value (math.ulp of the correctly rounded result). The measured
maxima are printed with ``-s`` (lines tagged [vecmath]) and quoted in ``docs/model.md``.
"""
from __future__ import annotations

import math
import os
import platform
import re
import subprocess
import sys

import numpy as np
import pytest
from numba import njit

from manipulator_sim import vecmath

mpmath = pytest.importorskip("mpmath")


@njit(cache=False)
def _sin_cos_many(x, s, c):
    for i in range(x.size):
        s[i], c[i] = vecmath.sin_cos(x[i])


@njit(cache=False)
def _exp_many(x, out):
    for i in range(x.size):
        out[i] = vecmath.exp(x[i])


def compiled_sin_cos(x):
    x = np.ascontiguousarray(x, dtype=np.float64)
    s, c = np.empty_like(x), np.empty_like(x)
    _sin_cos_many(x, s, c)
    return s, c


def compiled_exp(x):
    x = np.ascontiguousarray(x, dtype=np.float64)
    out = np.empty_like(x)
    _exp_many(x, out)
    return out


def ulp_error(got, x, fn):
    """The max over the points of |got - exact| / ulp(exact), exact from mpmath at 200 bits."""
    worst = 0.0
    with mpmath.workprec(200):
        for g, xi in zip(got, x):
            exact = fn(mpmath.mpf(float(xi)))
            r = float(exact)
            u = math.ulp(r) if r != 0.0 else math.ulp(0.0)
            worst = max(worst, float(abs(mpmath.mpf(float(g)) - exact)) / u)
    return worst


def ulp_diff(a, b):
    """The max |a - b| in ulp of b (against math.*)."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b) / np.spacing(np.abs(b))))


RANGES = [
    ("arm angles mod 2 pi", -2 * math.pi, 2 * math.pi, 4000),
    ("omega t, diverging angles", -1000.0, 1000.0, 3000),
    ("large", -1.6e6, 1.6e6, 2000),
]


@pytest.mark.parametrize("name, lo, hi, n", RANGES)
def test_sin_cos_within_1_ulp_of_exact(name, lo, hi, n):
    x = np.random.default_rng(abs(hash(name)) % 2**32).uniform(lo, hi, n)
    s, c = compiled_sin_cos(x)
    es, ec = ulp_error(s, x, mpmath.sin), ulp_error(c, x, mpmath.cos)
    ms = ulp_diff(s, [math.sin(v) for v in x])
    mc = ulp_diff(c, [math.cos(v) for v in x])
    print(f"\n[vecmath] sin/cos on {name} [{lo:g}, {hi:g}], {n} points: max error {es:.3f} / "
          f"{ec:.3f} ulp (exact), {ms:.0f} / {mc:.0f} ulp against math.sin / math.cos")
    assert es < 1.0 and ec < 1.0       # target 4 ulp; measured ~0.75
    assert ms <= 1.0 and mc <= 1.0


def test_sin_cos_dense_over_the_arms_range_against_math():
    """Every angle the arm reaches (mod 2 pi), densely: 400,001 points on [-2 pi, 2 pi] plus the
    exact multiples of pi/4 up to 100 pi.
    """
    x = np.concatenate([np.linspace(-2 * math.pi, 2 * math.pi, 400_001),
                        np.arange(-400, 401) * math.pi / 4])
    s, c = compiled_sin_cos(x)
    ms = ulp_diff(s[s != 0], np.array([math.sin(v) for v in x])[s != 0])
    mc = ulp_diff(c[c != 0], np.array([math.cos(v) for v in x])[c != 0])
    print(f"\n[vecmath] sin/cos dense on [-2 pi, 2 pi]: {ms:.0f} / {mc:.0f} ulp against math")
    assert ms <= 1.0 and mc <= 1.0
    np.testing.assert_allclose(s * s + c * c, 1.0, rtol=0, atol=4.5e-16)   # Pythagoras, 2 ulp of 1


def test_sin_cos_near_multiples_of_half_pi():
    """The hard cases of the argument reduction: the doubles nearest to n pi/2 (and a few ulp
    around them), where x - n pi/2 cancels almost every bit; |n| up to 1e6.
    """
    with mpmath.workprec(200):
        ns = [1, 2, 3, 4, 5, 7, 10, 31, 100, 355, 1000, 12345, 102943, 999999]
        base = [float(mpmath.mpf(n) * mpmath.pi / 2) for n in ns]
    x = np.array([b + k * math.ulp(b) for b in base for k in (-3, -1, 0, 1, 3)])
    x = np.concatenate([x, -x])
    s, c = compiled_sin_cos(x)
    es, ec = ulp_error(s, x, mpmath.sin), ulp_error(c, x, mpmath.cos)
    print("\n[vecmath] sin/cos near multiples of pi/2 (|n| <= 999999): max "
          f"error {es:.3f} / {ec:.3f} ulp")
    assert es < 1.0 and ec < 1.0


def test_sin_cos_beyond_the_documented_range_is_recorded():
    """No promise past 1.6e6 (no Payne-Hanek reduction): record the error at 1e7 and 1e9."""
    for mag in (1e7, 1e9):
        x = np.random.default_rng(5).uniform(-mag, mag, 300)
        s, _ = compiled_sin_cos(x)
        err = ulp_error(s, x, mpmath.sin)
        print(f"\n[vecmath] sin on [-{mag:g}, {mag:g}]: max error {err:.3g} ulp "
              "(outside the documented range)")
        assert np.all(np.abs(s) <= 1.0 + 1e-15)


def test_sin_cos_special_values():
    s, c = compiled_sin_cos(np.array([0.0, np.nan, np.inf, -np.inf, math.pi / 2, math.pi]))
    assert s[0] == 0.0 and c[0] == 1.0
    assert np.isnan(s[1:4]).all() and np.isnan(c[1:4]).all()
    assert s[4] == 1.0 and abs(c[4]) < 1e-16 and c[5] == -1.0 and abs(s[5]) < 1.3e-16


@pytest.mark.parametrize("lo, hi", [(-40.0, 40.0), (-708.0, 709.0), (-1.0, 1.0)])
def test_exp_within_1_ulp_of_exact(lo, hi):
    x = np.random.default_rng(int(hi)).uniform(lo, hi, 3000)
    got = compiled_exp(x)
    err = ulp_error(got, x, mpmath.exp)
    dm = ulp_diff(got, [math.exp(v) for v in x])
    print(f"\n[vecmath] exp on [{lo:g}, {hi:g}]: max error {err:.3f} ulp (exact), "
          f"{dm:.0f} ulp against math.exp")
    assert err < 1.0 and dm <= 1.0


def test_exp_clamps_instead_of_overflowing():
    got = compiled_exp(np.array([-1e300, -1000.0, -708.0, 709.0, 1000.0,
                                 np.inf, -np.inf, np.nan, 0.0]))
    assert got[0] == got[1] == got[2] == got[6] > 2.2250738585072014e-308  # normal, not subnormal
    assert got[3] == got[4] == got[5] < np.inf
    assert got[2] == pytest.approx(math.exp(-708.0), rel=2.3e-16)
    assert np.isnan(got[7]) and got[8] == 1.0


def test_numpy_path_equals_the_compiled_code():
    """The same source on NumPy arrays (the njit functions' Python bodies; what NUMBA_DISABLE_JIT=1
    runs for the benchmark's reference) agrees with the compiled code to the last bit or
    one ulp: the compiled code may fuse a multiply and an add
    (``fastmath={"contract"}``, an FMA rounds once).
    """
    rng = np.random.default_rng(9)
    x = rng.uniform(-2e3, 2e3, 20000)
    s, c = compiled_sin_cos(x)
    s_np, c_np = vecmath.sin_cos.py_func(x)
    assert ulp_diff(s, s_np) <= 1.0 and ulp_diff(c, c_np) <= 1.0
    assert np.mean(s == s_np) > 0.9                  # mostly bit-identical
    y = rng.uniform(-800, 800, 20000)
    assert ulp_diff(compiled_exp(y), vecmath.exp.py_func(y)) <= 1.0
    s, c = compiled_sin_cos(np.array([np.nan]))
    assert np.isnan(vecmath.sin_cos.py_func(np.array([np.nan]))[0]).all() and np.isnan(s).all()


def test_runs_with_jit_disabled():
    code = ("import numpy as np, math; from manipulator_sim import vecmath as v\nx = "
            "np.linspace(-7, 7, 101); s, c = v.sin_cos(x)\nassert np.max(np.abs(s - np.sin(x))) < "
            "3e-16 and np.max(np.abs(c - np.cos(x))) < 3e-16\nassert abs(v.exp(1.5) - "
            "math.exp(1.5)) < 5e-16 * math.exp(1.5)\n")
    subprocess.run([sys.executable, "-c", code], check=True,
                   env=dict(os.environ, NUMBA_DISABLE_JIT="1"), timeout=120)


@njit(cache=False, error_model="numpy")
def _lane_loop(x, s, c, y):
    for i in range(x.shape[0]):
        s[i], c[i] = vecmath.sin_cos(x[i])
        y[i] = vecmath.exp(x[i])


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="x86 instruction names")
def test_a_lane_loop_over_them_vectorizes():
    """What the module is for: the loop compiles to packed SIMD arithmetic and calls no libm."""
    z = np.zeros(64)
    _lane_loop(z, z.copy(), z.copy(), z.copy())
    asm = next(iter(_lane_loop.inspect_asm().values()))
    packed = len(re.findall(r"\bv?(?:mul|add|sub|f[n]?m(?:add|sub)\w*)pd\b", asm))
    scalar = len(re.findall(r"\bv?(?:mul|add|sub|f[n]?m(?:add|sub)\w*)sd\b", asm))
    assert packed >= 40 and packed >= scalar / 2, f"{packed} packed vs {scalar} scalar operations"
    for fn in ("sin", "cos", "exp"):
        assert not re.search(rf"\b(call\w*|movabsq)\s+\$?{fn}\b", asm), (f"a call to libm {fn} is "
                                                                         "left")
