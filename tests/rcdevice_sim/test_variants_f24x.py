"""The f24x arithmetic helpers (units/f24x.py) against integer models of HARDWARE.md 5.1.

Bounds: the rounding rule is bit-exact with the f24 codec of rchal.spec for every float32
(NaN aside: the codec saturates it, the datapath keeps it so that the pipeline counts it);
multiply and add are bit-exact with an integer model of the emulator's multiplier (17 x 17
bit product truncated) and adder (one guard bit, truncated); divide and square root are
within one f24 ULP (2^-16 relative) below the exact result; with fx = None every helper is
the bare IEEE operation and compiles to the same machine code as the bare expression.
"""
from __future__ import annotations

import re

import numpy as np
import pytest
from numba import njit

from rchal.spec.numformats import F24_MAX, f24_decode_array, f24_encode_array, f24_quantize_array
from rcdevice_sim.units.f24x import (FX_ON, add, div, dot3, guard_add64, is_on, mad, mul,
                                     pow_, q, q32, q64, sqrt, sub)

rng = np.random.default_rng(24)


def random_f24(n: int, lo: int = -40, hi: int = 40) -> np.ndarray:
    """Random f24 values (as float64) with exponents in [lo, hi) and both signs."""
    m = rng.integers(0, 1 << 16, n)
    e = rng.integers(lo, hi, n)
    s = rng.choice([-1.0, 1.0], n)
    return s * (1.0 + m / 65536.0) * np.exp2(e.astype(np.float64))


def parts(x: float) -> tuple[int, int, int]:
    """(sign, unbiased exponent, 17-bit significand) of a non-zero f24 value."""
    w = int(f24_encode_array(np.array([x]))[0])
    return w >> 23, ((w >> 16) & 0x7F) - 63, (w & 0xFFFF) | 0x10000


def build(sign: int, exp: int, sig: int, shift: int) -> float:
    """The f24 value of sign * sig * 2^(exp - shift), sig truncated to 17 significant bits."""
    if sig == 0:
        return 0.0
    n = sig.bit_length()
    if n > 17:
        shift -= n - 17
        sig >>= n - 17
    v = sig * 2.0 ** (exp - shift)
    v = -v if sign else v
    return float(f24_quantize_array(np.array([v]))[0])


def ref_mul(a: float, b: float) -> float:
    sa, ea, ma = parts(a)
    sb, eb, mb = parts(b)
    return build(sa ^ sb, ea + eb, ma * mb, 32)


def ref_add(a: float, b: float) -> float:
    if a == 0 or b == 0:
        return a + b
    (sa, ea, ma), (sb, eb, mb) = parts(a), parts(b)
    if (ea, ma) < (eb, mb):
        (sa, ea, ma), (sb, eb, mb) = (sb, eb, mb), (sa, ea, ma)
    big = ma << 1                      # one guard bit
    small = (mb << 1) >> (ea - eb)     # aligned, bits below the guard bit dropped
    sig = big + small if sa == sb else big - small
    return build(sa, ea, sig, 17)


@njit(cache=True)
def _ops(a, b, fx):
    return mul(a, b, fx), add(a, b, fx), sub(a, b, fx), div(a, b, fx), sqrt(abs(a), fx), is_on(fx)


def test_rounding_rule_is_the_codec_for_every_kind_of_float32():
    bits = rng.integers(0, 1 << 32, 200_000, dtype=np.uint64).astype(np.uint32)
    special = np.array([0, 0x80000000, 1, 0x007FFFFF, 0x20800000, 0x20FFFFFF, 0x5F7FFFFF,
                        0x5F800000, 0x7F800000, 0xFF800000, 0x3F800000, 0x3F80007F, 0x3F800080],
                       dtype=np.uint32)
    x = np.concatenate([bits, special]).view(np.float32)
    x = x[~np.isnan(x)]
    expect = f24_quantize_array(x)
    got32 = np.array([q32(v) for v in x[:20000]] , dtype=np.float32)
    assert np.array_equal(got32.view(np.uint32), expect[:20000].view(np.uint32))
    got64 = np.array([q64(float(v)) for v in x], dtype=np.float64).astype(np.float32)
    assert np.array_equal(got64, expect)


def test_flush_and_saturation_limits():
    assert q64(2.0 ** -62) == 2.0 ** -62 and q64(np.nextafter(2.0 ** -62, 0)) == 0.0
    assert q64(2.0 ** 64) == 2.0 ** 64 and q64(2.0 ** 65) == F24_MAX and q64(-np.inf) == -F24_MAX
    assert np.isnan(q64(np.nan)) and np.isnan(q32(np.float32(np.nan)))


def test_multiply_is_the_truncated_17_bit_product():
    a, b = random_f24(3000), random_f24(3000)
    for x, y in zip(a, b):
        assert _ops(x, y, FX_ON)[0] == ref_mul(x, y), (x, y)


def test_add_and_subtract_keep_one_guard_bit():
    a = random_f24(3000, -8, 8)
    b = random_f24(3000, -30, 8)
    for x, y in zip(a, b):
        r = _ops(x, y, FX_ON)
        assert r[1] == ref_add(x, y), (x, y)
        assert r[2] == ref_add(x, -y), (x, y)
    # the guard bit, not exact arithmetic: 1 - 2^-20 stays 1 (exact-then-truncate: 1 - 2^-17)
    assert guard_add64(1.0, -2.0 ** -20) == 1.0
    assert guard_add64(1.0, -2.0 ** -17) == 1.0 - 2.0 ** -17


def test_divide_and_square_root_are_within_one_ulp_below():
    a, b = random_f24(3000, -25, 25), random_f24(3000, -25, 25)
    for x, y in zip(a, b):
        r = _ops(x, y, FX_ON)
        for got, exact in ((r[3], x / y), (r[4], np.sqrt(abs(x)))):
            assert abs(got) <= abs(exact) and abs(exact) - abs(got) <= abs(exact) * 2.0 ** -16


def test_division_by_zero_and_power_of_zero():
    assert _ops(3.0, 0.0, FX_ON)[3] == F24_MAX and _ops(-3.0, 0.0, FX_ON)[3] == -F24_MAX
    assert _ops(0.0, 0.0, FX_ON)[3] == 0.0 and _ops(0.0, 5.0, FX_ON)[3] == 0.0

    @njit
    def p(a, b, fx):
        return pow_(a, b, fx)
    assert p(0.0, 0.0, FX_ON) == 0.0 and p(0.0, 0.0, None) == 1.0
    assert p(0.5, 2.0, FX_ON) == 0.25


def test_off_is_the_bare_ieee_operation():
    a, b = random_f24(500), random_f24(500)
    for x, y in zip(a, b):
        r = _ops(x, y, None)
        assert r == (x * y, x + y, x - y, x / y, np.sqrt(abs(x)), False)
    f32 = _ops(np.float32(1.1), np.float32(3.3), None)
    assert f32[0] == np.float32(1.1) * np.float32(3.3)


@njit(cache=False)  # inspect_asm needs a compile in this process (cached code has no asm)
def _with_helpers(v, w, c, fx):
    return q(add(mad(v[0], w[0], c, fx), div(dot3(v, w, fx), sqrt(c, fx), fx), fx), fx)


@njit(cache=False)
def _bare(v, w, c):
    return (v[0] * w[0] + c) + (v[0] * w[0] + v[1] * w[1] + v[2] * w[2]) / np.sqrt(c)


def _fp_instructions(asm: str) -> list[str]:
    ops = re.findall(r"^\s+(v?(?:mul|add|sub|div|sqrt|fmadd\w*)[sp]d)\b", asm, re.M)
    return sorted(ops)


@pytest.mark.slow
def test_off_costs_nothing_same_machine_code():
    """Slow: compiles its own two functions (not cached) and reads their machine code."""
    v = np.array([1.0, 2.0, 3.0])
    w = np.array([0.5, 0.25, 4.0])
    assert _with_helpers(v, w, 2.0, None) == _bare(v, w, 2.0)
    with_h = _with_helpers.inspect_asm(_with_helpers.signatures[0])
    bare = _bare.inspect_asm(_bare.signatures[0])
    assert len(_fp_instructions(bare)) >= 8
    assert _fp_instructions(with_h) == _fp_instructions(bare)
    assert "frexp" not in with_h
    # and on, the same source rounds after each operation
    on = _with_helpers(v, w, 2.0, FX_ON)
    assert on != _bare(v, w, 2.0) and on == float(f24_quantize_array(np.array([on]))[0])


def test_float32_operands_round_on_float32():
    @njit
    def f(a, fx):
        return q(a, fx)
    x = np.float32(1.2345678)
    assert f(x, FX_ON) == f24_decode_array(f24_encode_array(np.array([x])))[0]
