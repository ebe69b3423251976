"""The number formats of the RayCore 1000 (HARDWARE.md section 5), bit-exact.

f24: sign bit 23, exponent bits 22:16 (bias 63), fraction bits 15:0. Encoding goes through
float32 (round to nearest) and then *truncates* the fraction; magnitudes below 2^-62 flush
to +0, magnitudes of 2^65 and more (and Inf/NaN) saturate to 0x7FFFFF with the sign kept.
Decoding maps the all-zero word to +0.0 and every other word to its float32 value.

f16: the 16-bit transmittance format of the transmit records (values in [2^-15, 1]).

fixed: signed S15.16 (DESIGN.md section 5 fixes the vendor's unsigned reading).

Every codec has a vectorised numpy form; the scalar forms are thin wrappers, so there is
one implementation of each rule. The f24 array codecs work in place on blocks of BLOCK
values (a scene's records are a million of them).
"""
from __future__ import annotations

import numpy as np

F24_MASK = 0xFFFFFF
F24_SIGN = 0x800000
F24_MAX_MAG = 0x7FFFFF
F24_ONE = 0x3F0000
F24_BIAS = 63
F24_MIN_POSITIVE = 2.0 ** -62
F24_MAX = (1.0 + 0xFFFF / 65536.0) * 2.0 ** 64
F24_ULP_REL = 2.0 ** -16


BLOCK = 1 << 16
"""Values the array codecs work on at a time: the temporaries of a block stay in the CPU's
cache, where a whole scene's (a million values) would each be a fresh allocation to fault in."""


def _by_blocks(a: np.ndarray, codec, dtype) -> np.ndarray:
    """``codec(a)`` computed on blocks of about BLOCK values (whole rows of ``a``) into one
    C-contiguous array of ``dtype``."""
    if a.ndim == 0 or a.size <= BLOCK:
        return codec(a)
    out = np.empty(a.shape, dtype=dtype)
    rows = max(1, BLOCK * len(a) // a.size)
    for s in range(0, len(a), rows):
        out[s:s + rows] = codec(a[s:s + rows])
    return out


def _f24_encode_block(x: np.ndarray) -> np.ndarray:
    b = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32)
    # b >> 7 without the sign is the exponent above the top 16 bits of the fraction, so that
    # subtracting 64 << 16 rebiases it (for the exponents kept: 65..191)
    out = b >> np.uint32(7)
    out &= np.uint32(0xFFFFFF)
    flush = out < np.uint32(65 << 16)
    saturate = out >= np.uint32(192 << 16)
    out -= np.uint32(64 << 16)
    out[saturate] = F24_MAX_MAG
    sign = b >> np.uint32(8)
    sign &= np.uint32(F24_SIGN)
    out |= sign
    out[flush] = 0
    return out


def f24_encode_array(x: np.ndarray) -> np.ndarray:
    """Encode values (any float dtype) to f24 words (uint32 array of the same shape)."""
    return _by_blocks(np.asarray(x), _f24_encode_block, np.uint32)


def _f24_decode_block(w: np.ndarray) -> np.ndarray:
    # exponent and fraction move up together: ((e << 16 | m) + (64 << 16)) << 7 is
    # (e + 64) << 23 | m << 7, and e + 64 <= 191 never reaches the sign bit
    bits = w & np.uint32(F24_MAX_MAG)
    bits += np.uint32(64 << 16)
    bits <<= np.uint32(7)
    sign = w & np.uint32(F24_SIGN)
    sign <<= np.uint32(8)
    bits |= sign
    bits[bits == np.uint32(64 << 23)] = 0   # only the all-zero word gives exactly this
    return bits.view(np.float32)


def f24_decode_array(w: np.ndarray) -> np.ndarray:
    """Decode f24 words (low 24 bits of each element) to float32 values."""
    w = np.asarray(w, dtype=np.uint32)
    if w.ndim == 0:     # decoded as an array of one (the block works in place)
        return _f24_decode_block(w.reshape(1)).reshape(())
    return _by_blocks(w, _f24_decode_block, np.float32)


def f24_quantize_array(x: np.ndarray) -> np.ndarray:
    """The float32 value that an f24 field stores for x (encode then decode)."""
    return f24_decode_array(f24_encode_array(x))


def f24_encode(x: float) -> int:
    """Scalar f24 encode."""
    return int(f24_encode_array(np.array([x]))[0])


def f24_decode(w: int) -> float:
    """Scalar f24 decode."""
    return float(f24_decode_array(np.array([w & F24_MASK], dtype=np.uint32))[0])


def f24_quantize(x: float) -> float:
    """Scalar: the value an f24 field stores for x."""
    return f24_decode(f24_encode(x))


def f16_encode_array(x: np.ndarray) -> np.ndarray:
    """Encode transmittances to f16 (uint16): clamp to [0, 1], keep e in [48, 63] only."""
    f = f24_encode_array(np.clip(np.asarray(x, dtype=np.float32), 0.0, 1.0)) >> 4
    ok = (f & 0xF0000) == 0x30000
    return np.where(ok, f & 0xFFFF, 0).astype(np.uint16)


def f16_expand_array(h: np.ndarray) -> np.ndarray:
    """The device's expansion of f16 to f24 words: h != 0 -> (h << 4) | 0x300000."""
    h = np.asarray(h, dtype=np.uint32)
    return np.where(h != 0, (h << 4) | 0x300000, 0).astype(np.uint32)


def f16_decode_array(h: np.ndarray) -> np.ndarray:
    """Decode f16 to float32 as the device does."""
    return f24_decode_array(f16_expand_array(h))


def f16_encode(x: float) -> int:
    """Scalar f16 encode."""
    return int(f16_encode_array(np.array([x]))[0])


def f16_decode(h: int) -> float:
    """Scalar f16 decode (device expansion)."""
    return float(f16_decode_array(np.array([h]))[0])


def fixed_to_float_array(v: np.ndarray) -> np.ndarray:
    """Signed S15.16 fixed point (int32 patterns) to float64."""
    return np.asarray(v).astype(np.int64).astype(np.int32).astype(np.float64) / 65536.0


def fixed_to_float(v: int) -> float:
    """Scalar S15.16 to float; accepts the 32-bit pattern or a signed int."""
    v &= 0xFFFFFFFF
    if v & 0x80000000:
        v -= 1 << 32
    return v / 65536.0


def float_to_fixed(x: float) -> int:
    """Float to S15.16 (truncation toward zero, as the vendor getters do), as a signed int."""
    return int(np.int32(np.clip(np.trunc(x * 65536.0), -2**31, 2**31 - 1)))
