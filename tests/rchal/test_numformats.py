"""f24 / f16 / fixed codecs against the fact sheet's examples (HARDWARE.md 5) and properties."""
import math

import numpy as np
from hypothesis import given, strategies as st

from rchal.spec.numformats import (F24_MAX, f16_decode, f16_encode, f24_decode, f24_decode_array,
                                   f24_encode, f24_encode_array, fixed_to_float, float_to_fixed)

FACT_SHEET = [(1.0, 0x3F0000), (2.0, 0x400000), (0.5, 0x3E0000), (-1.0, 0xBF0000),
              (256.0, 0x470000), (1 / 512, 0x360000), (0.1, 0x3B9999), (2.0 ** -15, 0x300000),
              (2.0 ** -26, 0x250000), (3.68904e19, 0x7FFFF5), (-0.008, 0xB80624)]


def test_fact_sheet_encodings():
    for x, w in FACT_SHEET:
        assert f24_encode(x) == w, (x, hex(f24_encode(x)), hex(w))


def test_fact_sheet_decodings():
    assert f24_decode(0x3B9999) == np.float32(0.0999994277954)
    assert abs(f24_decode(0x3EFFFF) - 0.99999237) < 1e-8
    assert abs(f24_decode(0xB80624) + 0.0079999) < 1e-7
    assert f24_decode(0) == 0.0
    assert abs(f24_decode(0x800000) + 1.0842e-19) < 1e-22  # e = 0 but not all zero
    assert f24_decode(0x010000) == 2.0 ** -62
    assert f24_decode(0x7FFFFF) == F24_MAX


def test_flush_to_zero_below_2_pow_minus_62():
    assert f24_encode(2.0 ** -62) == 0x010000
    assert f24_encode(np.nextafter(np.float32(2.0 ** -62), np.float32(0))) == 0
    assert f24_encode(-1e-30) == 0  # the sign is dropped
    assert f24_encode(0.0) == 0 and f24_encode(-0.0) == 0


def test_saturation():
    assert f24_encode(2.0 ** 65) == 0x7FFFFF
    assert f24_encode(-(2.0 ** 65)) == 0xFFFFFF
    assert f24_encode(math.inf) == 0x7FFFFF
    assert f24_encode(-math.inf) == 0xFFFFFF
    assert f24_encode(math.nan) & 0x7FFFFF == 0x7FFFFF
    assert f24_encode(2.0 ** 64 * 1.5) == 0x7F8000  # largest binade still encodes exactly


@given(st.floats(min_value=2.0 ** -62, max_value=2.0 ** 64, allow_subnormal=False), st.booleans())
def test_round_trip_within_format_error(mag, negative):
    x = np.float32(-mag if negative else mag)
    q = f24_decode(f24_encode(x))
    assert np.sign(q) == np.sign(x)
    assert abs(q) <= abs(x)                      # truncation toward zero
    assert abs(x) - abs(q) <= abs(x) * 2.0 ** -16  # at most one ULP below
    assert f24_encode(q) == f24_encode(x)        # representable values are fixed points


@given(st.lists(st.floats(allow_nan=False, width=32), min_size=1, max_size=50))
def test_vectorised_equals_scalar(xs):
    words = f24_encode_array(np.array(xs, dtype=np.float32))
    assert [int(w) for w in words] == [f24_encode(x) for x in xs]
    np.testing.assert_array_equal(f24_decode_array(words), [f24_decode(int(w)) for w in words])


def test_order_of_non_negative_patterns_is_numeric_order():
    xs = np.sort(np.abs(np.random.default_rng(1).normal(size=1000) * 1e3)).astype(np.float32)
    assert np.all(np.diff(f24_encode_array(xs).astype(np.int64)) >= 0)


def test_f16_fact_sheet():
    for x, h in ((1.0, 0xF000), (0.5, 0xE000), (0.25, 0xD000), (2.0 ** -14, 0x1000), (0.0, 0)):
        assert f16_encode(x) == h, (x, hex(f16_encode(x)))
    assert f16_encode(2.0) == 0xF000          # clamped to 1
    assert f16_encode(2.0 ** -16) == 0         # below the format's range
    assert f16_decode(0xF000) == 1.0 and f16_decode(0xE000) == 0.5 and f16_decode(0) == 0.0


@given(st.floats(min_value=2.0 ** -14, max_value=1.0))
def test_f16_round_trip(x):
    assert abs(f16_decode(f16_encode(x)) - x) <= x * 2.0 ** -12


def test_fixed_point_is_signed():
    assert fixed_to_float(0x00010000) == 1.0
    assert fixed_to_float(0xFFFF0000) == -1.0      # the vendor reads 65535.0 here (a bug)
    assert fixed_to_float(-0x8000) == -0.5
    assert float_to_fixed(-1.5) == -0x18000
    assert float_to_fixed(1.99999) == 0x1FFFF


def test_every_pattern_decodes_to_its_value():
    """All 2**24 patterns against the fact sheet's formula (sign, 7-bit exponent biased by 63,
    16-bit fraction with a hidden one; only the all-zero pattern is 0), bits above 24 ignored."""
    w = np.arange(1 << 24, dtype=np.uint32)
    s, e, m = w >> 23, (w >> 16) & 0x7F, w & 0xFFFF
    expect = np.where(s == 1, -1.0, 1.0) * np.ldexp(1.0 + m / 65536.0, e.astype(np.int64) - 63)
    expect[0] = 0.0
    got = f24_decode_array(w)
    assert got.dtype == np.float32
    assert np.array_equal(got.astype(np.float64), expect)
    assert np.array_equal(f24_decode_array(w | np.uint32(0xFF000000)), got)
