"""The hardware's f24 arithmetic for the f24x precision variant, free for the other variants.

Models: HARDWARE.md 5.1, "hardware arithmetic as modelled by the emulator" -- every result of
the datapath is an f24 value: the fraction truncated to 16 bits (toward zero, never rounded
up), magnitudes below 2^-62 flushed to +0, magnitudes of 2^65 and more saturated to the
largest f24 magnitude 0x7FFFFF (about 3.6893e19) with the sign kept. On top of that rule:
* multiply: the exact product of the two f24 significands (17 x 17 bits, exact in float64)
  truncated: exactly the emulator's multiplier;
* add / subtract: the smaller operand aligned to the larger one's exponent keeping one guard
  bit (the bits below it dropped, toward zero), the exact sum of the aligned operands, then
  truncated: the emulator's adder;
* divide, reciprocal, square root, power: the exact float64 result truncated (the emulator's
  tables are within about 2^-15.5 relative; the model is within 2^-16); x / 0 gives the
  largest magnitude with the sign of x (0 / 0 gives 0, as 0 / x does); x^y with x = 0 is 0
  (also for y = 0, as the emulator's log table has no entry for 0).
Does not model: the exponent wrap modulo 128 of the emulator's adder on overflow (the model
saturates, as every other unit does), the exact table values of the reciprocal, square root
and log/exp units.

How a kernel uses it: every operation is written ``mul(a, b, fx)``, ``add(a, b, fx)`` ...
and ``fx`` is a compile-time switch carried by its *type*: ``None`` (the f24, f32 and f64
variants) makes each helper the bare operation; an integer (``FX_ON``, the f24x variant)
makes each helper the rounded operation. The helpers are compiled once per signature and
called, not inlined at numba IR level: LLVM inlines them (the bare operation is one
instruction), and numba's IR inlining, which copies and re-types the helper at each of the
hundreds of call sites, made the f24x kernels' compile 60% longer and the others' 10%
(docs/performance.md); the images are bit for bit the same either way. ``is_on`` alone is
inlined: it is the compile-time constant that lets numba drop a switched-off unit's code
before typing it. The kernels are specialised by numba per argument type,
so the switch costs nothing at run time and there is one source for all four variants.
The helpers take float32 or float64 operands; the f24x variant runs them on float64 so
that products and sums are exact before the truncation.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from rchal.spec.numformats import F24_MAX

FX_ON = 1
"""The value of ``fx`` that switches the f24 arithmetic on (any integer does)."""
FX_OFF = None

_F64_LOW = np.uint64((1 << 36) - 1)      # float64 fraction bits below the 16 f24 ones
_F32_LOW = np.uint32(0x7F)               # float32 fraction bits below the 16 f24 ones
_F64_FLUSH_E = np.uint64(1023 - 62)      # biased float64 exponent of 2^-62
_F64_SAT_E = np.uint64(1023 + 65)        # ... of 2^65
_F32_FLUSH_E = np.uint32(127 - 62)
_F32_SAT_E = np.uint32(127 + 65)
_SIGN64 = np.uint64(1 << 63)

_called = njit(cache=True, _nrt=False)
"""The rounded operations are compiled once and called: inlined at numba IR level into every
operation of the kernels they made the f24x compile take minutes (numba re-types an inlined
function at each call site); LLVM still inlines the calls where it pays."""


def _off(fx) -> bool:
    return isinstance(fx, (types.NoneType, types.Omitted))


# -- the rounding rule, on float64 and float32 values (also callable from Python) ----------

@_called
def q64(x):
    """A float64 value rounded to the f24 grid: truncate, flush, saturate (NaN stays NaN)."""
    b = np.float64(x).view(np.uint64)
    e = (b >> np.uint64(52)) & np.uint64(0x7FF)
    if x != x:
        return x
    if e < _F64_FLUSH_E:
        return 0.0
    if e >= _F64_SAT_E:
        return -F24_MAX if b & _SIGN64 else F24_MAX
    return np.uint64(b & ~_F64_LOW).view(np.float64)


@_called
def q32(x):
    """A float32 value rounded to the f24 grid (the f24 codec's encode then decode)."""
    b = np.float32(x).view(np.uint32)
    e = (b >> np.uint32(23)) & np.uint32(0xFF)
    if x != x:
        return x
    if e < _F32_FLUSH_E:
        return np.float32(0.0)
    if e >= _F32_SAT_E:
        return np.float32(-F24_MAX) if b >> np.uint32(31) else np.float32(F24_MAX)
    return np.uint32(b & ~_F32_LOW).view(np.float32)


@_called
def guard_add64(a, b):
    """The adder on two f24 values held in float64: align with one guard bit, add, round."""
    if a == 0:
        return q64(b)
    if b == 0:
        return q64(a)
    if abs(a) >= abs(b):
        big, small = a, b
    else:
        big, small = b, a
    _m, e = math.frexp(big)          # |big| = m 2^e, m in [0.5, 1): one f24 ULP is 2^(e - 17)
    aligned = math.ldexp(np.trunc(math.ldexp(small, 18 - e)), e - 18)
    return q64(big + aligned)


@_called
def div64(a, b):
    """The divider: truncated quotient; x / 0 the signed maximum, 0 / x = 0 / 0 = 0."""
    if b == 0:
        if a == 0:
            return 0.0
        if a != a:
            return a
        return -F24_MAX if a < 0 else F24_MAX
    return q64(a / b)


@_called
def pow64(a, b):
    """The power unit: truncated a ** b, 0 when a is 0 (also for b = 0)."""
    if a == 0:
        return 0.0
    return q64(a ** b)


# -- the switchable operations of the kernels ----------------------------------------------

def q(x, fx):
    """x rounded to the f24 grid when fx is on; else x unchanged."""
    raise NotImplementedError("compiled by numba only")


def mul(a, b, fx):
    """a * b (f24x: the truncated product)."""
    raise NotImplementedError("compiled by numba only")


def add(a, b, fx):
    """a + b (f24x: aligned with one guard bit, truncated)."""
    raise NotImplementedError("compiled by numba only")


def sub(a, b, fx):
    """a - b (f24x: the adder with -b)."""
    raise NotImplementedError("compiled by numba only")


def div(a, b, fx):
    """a / b (f24x: truncated; x / 0 the signed maximum, 0 / x = 0)."""
    raise NotImplementedError("compiled by numba only")


def sqrt(a, fx):
    """Square root (f24x: truncated)."""
    raise NotImplementedError("compiled by numba only")


def pow_(a, b, fx):
    """a ** b (f24x: truncated; 0 ** y = 0)."""
    raise NotImplementedError("compiled by numba only")


def mad(a, b, c, fx):
    """a * b + c (f24x: two rounded operations)."""
    raise NotImplementedError("compiled by numba only")


def dot3(a, b, fx):
    """a[0] b[0] + a[1] b[1] + a[2] b[2] of two 3-vectors, summed left to right."""
    raise NotImplementedError("compiled by numba only")


def is_on(fx):
    """True, a compile-time constant, when fx switches the f24 arithmetic on."""
    raise NotImplementedError("compiled by numba only")


@overload(q)
def _ov_q(x, fx):
    if _off(fx):
        return lambda x, fx: x
    if isinstance(x, types.Float) and x.bitwidth == 32:
        return lambda x, fx: q32(x)
    return lambda x, fx: q64(np.float64(x))


@overload(mul)
def _ov_mul(a, b, fx):
    if _off(fx):
        return lambda a, b, fx: a * b
    return lambda a, b, fx: q64(np.float64(a) * np.float64(b))


@overload(add)
def _ov_add(a, b, fx):
    if _off(fx):
        return lambda a, b, fx: a + b
    return lambda a, b, fx: guard_add64(np.float64(a), np.float64(b))


@overload(sub)
def _ov_sub(a, b, fx):
    if _off(fx):
        return lambda a, b, fx: a - b
    return lambda a, b, fx: guard_add64(np.float64(a), -np.float64(b))


@overload(div)
def _ov_div(a, b, fx):
    if _off(fx):
        return lambda a, b, fx: a / b
    return lambda a, b, fx: div64(np.float64(a), np.float64(b))


@overload(sqrt)
def _ov_sqrt(a, fx):
    if _off(fx):
        return lambda a, fx: np.sqrt(a)
    return lambda a, fx: q64(np.sqrt(np.float64(a)))


@overload(pow_)
def _ov_pow(a, b, fx):
    if _off(fx):
        return lambda a, b, fx: a ** b
    return lambda a, b, fx: pow64(np.float64(a), np.float64(b))


@overload(mad)
def _ov_mad(a, b, c, fx):
    if _off(fx):
        return lambda a, b, c, fx: a * b + c
    return lambda a, b, c, fx: guard_add64(q64(np.float64(a) * np.float64(b)), np.float64(c))


@overload(dot3)
def _ov_dot3(a, b, fx):
    if _off(fx):
        return lambda a, b, fx: a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    def impl(a, b, fx):
        s = guard_add64(q64(np.float64(a[0]) * np.float64(b[0])),
                        q64(np.float64(a[1]) * np.float64(b[1])))
        return guard_add64(s, q64(np.float64(a[2]) * np.float64(b[2])))
    return impl


@overload(is_on, inline="always")
def _ov_is_on(fx):
    if _off(fx):
        return lambda fx: False
    return lambda fx: True
