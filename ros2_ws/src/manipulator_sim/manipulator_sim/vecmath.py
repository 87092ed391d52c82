"""sin, cos and exp that vectorize: argument reduction plus polynomial, arithmetic only.

The llvmlite wheels have no SVML, so ``math.sin``/``np.exp`` in a numba loop stay scalar libm calls
and keep LLVM from vectorizing it. These are fdlibm's kernels with every branch on the argument
replaced by arithmetic (the same source runs on NumPy arrays under ``NUMBA_DISABLE_JIT=1``): within
1 ulp for |x| < 1.6e6 (sin, cos) and on [-708, 709] (exp, whose argument is clamped there). They
need IEEE arithmetic as written: no fast-math flag but ``contract``. The algorithms and the
measured accuracy: ``docs/model.md``, section 3 ("Trigonometry that vectorizes").
"""
from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

# Round-to-integer constant: v + 1.5 * 2^52 has the integer rint(v) in its low mantissa bits.
_RND = 6755399441055744.0
_RND_BITS = int(np.float64(_RND).view(np.int64))

# --- sin / cos (fdlibm e_rem_pio2.c, k_sin.c, k_cos.c) ----------------------------------------
_INVPIO2 = 6.36619772367581382433e-01   # 2/pi
_PIO2_1 = 1.57079632673412561417e+00    # first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11    # second 33 bits of pi/2
_PIO2_2T = 2.02226624879595063154e-21   # pi/2 - (_PIO2_1 + _PIO2_2)
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11

# --- exp (fdlibm e_exp.c) ------------------------------------------------------------------------
_INVLN2 = 1.44269504088896338700e+00
_LN2HI = 6.93147180369123816490e-01
_LN2LO = 1.90821492927058770002e-10
_P1 = 1.66666666666666019037e-01
_P2 = -2.77777777770155933842e-03
_P3 = 6.61375632143793436117e-05
_P4 = -1.65339022054652515390e-06
_P5 = 4.13813679705723846039e-08
#: exp's argument range: outside it the argument is clamped (no subnormal, zero or infinite
#: result or intermediate; docs/model.md, section 3).
EXP_MIN, EXP_MAX = -708.0, 709.0


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def sin_cos(x):
    """(sin x, cos x), each within 1 ulp of the exact value for |x| < 1.6e6 (docs/model.md).
    NaN and +/-inf give NaN. Arithmetic only: vectorizes in a lane loop and runs on NumPy arrays.
    """
    # x = n pi/2 + (y0 + y1)
    fn = (x * _INVPIO2 + _RND) - _RND
    t = x - fn * _PIO2_1                     # exact (|fn| < 2^20, _PIO2_1 has 33 bits)
    w = fn * _PIO2_2                         # exact likewise
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)        # what r lost, and the third part of pi/2
    y0 = r - w
    y1 = (r - y0) - w
    # kernels on [-pi/4, pi/4]: sin(y0 + y1), cos(y0 + y1)
    z = y0 * y0
    v = z * y0
    ps = _S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))
    sr = y0 - ((z * (0.5 * y1 - v * ps) - y1) - v * _S1)
    pc = z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4 + z * (_C5 + z * _C6)))))
    hz = 0.5 * z
    wc = 1.0 - hz
    cr = wc + (((1.0 - wc) - hz) + (z * pc - y0 * y1))
    # quadrant q = n mod 4 as two bits: odd = q & 1 swaps sin and cos, half = q >> 1 negates sin;
    # cos is negative in quadrants 1 and 2 (half xor odd).
    q = fn - 4.0 * np.floor(fn * 0.25)
    half = np.floor(q * 0.5)
    odd = q - 2.0 * half
    s_sign = 1.0 - 2.0 * half
    c_sign = 1.0 - 2.0 * (half + odd - 2.0 * half * odd)
    return (s_sign * (odd * cr + (1.0 - odd) * sr),
            c_sign * (odd * sr + (1.0 - odd) * cr))


def _pow2(m):
    """2^k for ``m = k + 1.5 * 2^52`` (k an integer in [-1022, 1023]): NumPy version (exact)."""
    with np.errstate(invalid="ignore"):
        return np.ldexp(1.0, np.asarray(m - _RND).astype(np.int64))


@intrinsic
def _bits_as_float(typingctx, bits):
    if bits != types.int64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.int64), codegen


@intrinsic
def _float_as_bits(typingctx, x):
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return types.int64(types.float64), codegen


@overload(_pow2, inline="always")
def _pow2_compiled(m):
    """Compiled version of :func:`_pow2`: the low bits of m are k + 2^51; k + 1023 shifted into the
    exponent field is 2^k (integer operations, vectorize).
    """
    if m != types.float64:
        return None

    def impl(m):
        return _bits_as_float((_float_as_bits(m) - _RND_BITS + 1023) << 52)

    return impl


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def exp(x):
    """e^x within 1 ulp for x in [-708, 709]; the argument is clamped to that range (no subnormal,
    zero or infinite result). NaN gives NaN. Arithmetic only: vectorizes, runs on NumPy arrays.
    """
    x = np.minimum(np.maximum(x, EXP_MIN), EXP_MAX)
    m = x * _INVLN2 + _RND
    k = m - _RND
    hi = x - k * _LN2HI                      # exact
    lo = k * _LN2LO
    r = hi - lo
    t = r * r
    c = r - t * (_P1 + t * (_P2 + t * (_P3 + t * (_P4 + t * _P5))))
    y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)
    return y * _pow2(m)


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def sin(x):
    """Sine: sin x (see :func:`sin_cos`)."""
    return sin_cos(x)[0]


@njit(cache=True, forceinline=True, error_model="numpy", fastmath={"contract"})
def cos(x):
    """Cosine: cos x (see :func:`sin_cos`)."""
    return sin_cos(x)[1]
