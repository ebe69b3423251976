"""Texture unit: level selection, wrapping and the integer bilinear filter.

Models: ALGORITHMS.md 6.7 -- lambda = T * base_lod / distance (T the path length from the
eye), level = ceil(log2 lambda) taken on the f24 value (exponent, +1 when the 16-bit
fraction is non-zero), clamped to [0, log2(min(W, H)) - 3]; with OPTION.lod = 0 or the
texture word's mipmap bit 0 the level is 0 ([inferred]). The fetch at level L uses the
16-bit coordinate fraction s, x = floor(s w), fx = floor(256 s w) mod 256, texel corners at
integer coordinates (no half-texel shift), channel values 0..255 with 255 read as 256, the
integer weights B = fx(256-fy)/256, C = (256-fx)fy/256, D = fx fy/256, A = 256-B-C-D
(floors) and result = (c00 A/64 + c10 B/64 + c01 C/64 + c11 D/64) >> 2 (floors), 255 -> 256.
Normal maps (6.8) read the nearest texel (x, y) of their level.
Wrap (HARDWARE 6.4, the recommended model, beyond the emulator's repeat-only): repeat bit 1
and mirror 0: s = frac(u), a neighbour index equal to the size wraps to 0; repeat 1 and
mirror 1: mirrored repeat (odd periods reflected, s -> 1 - s; a neighbour past the edge
reflects onto the edge texel); repeat 0: clamp (s clamped to [0, 1 - 2^-16], neighbour
index clamped to size - 1); a mirror bit without repeat is clamp.
Texels come from a linear RGBA uint8 array decoded from the tiled layout of HARDWARE 6.2 once
per memory generation (``rcdevice_sim.texcache``); each level of each texture has its offset
in the per-material table row (TT_* columns).
Does not model: the texture cache and its miss counters, the bus.
Choices: non-finite or huge coordinates (|u| >= 2^40) read as 0 so that no integer
conversion overflows; a level beyond the decoded chain is clamped to the last decoded level.
"""
from __future__ import annotations

import math

import numpy as np
from ..abi import C_TEXELS, TT_LOGH, TT_LOGW, TT_MAXLEVEL, TT_MIPMAP, TT_MIRROR_U, TT_MIRROR_V, \
    TT_OFF, TT_REPEAT_U, TT_REPEAT_V
from .jit import helper, kernel

COORD_LIMIT = 2.0 ** 40


@helper
def select_level(path_length, base_lod, distance, row, lod_on):
    """Mip level of a fetch (6.7); 0 without lod or without a mip chain."""
    if not lod_on or row[TT_MIPMAP] == 0 or not distance > 0:
        return 0
    lam = path_length * base_lod / distance
    if not (lam > 0 and lam < COORD_LIMIT):
        return 0 if not lam >= COORD_LIMIT else row[TT_MAXLEVEL]
    m, e = math.frexp(np.float64(lam))
    # lam = (1 + f) 2^(e - 1); the f24 fraction keeps the top 16 bits of f
    frac16 = int((2.0 * m - 1.0) * 65536.0)
    level = e - 1 + (1 if frac16 != 0 else 0)
    if level < 0:
        return 0
    if level > row[TT_MAXLEVEL]:
        return row[TT_MAXLEVEL]
    return level


@helper
def _coord16(u, repeat, mirror):
    """16-bit fraction of a texture coordinate under the wrap mode."""
    if not abs(u) < COORD_LIMIT:
        u = 0.0
    if repeat:
        fl = math.floor(u)
        s = int((u - fl) * 65536.0) & 0xFFFF
        if mirror and (np.int64(fl) & 1):
            s = 0xFFFF - s
        return s
    if u <= 0:
        return 0
    s = int(u * 65536.0)
    return 0xFFFF if s > 0xFFFF else s


@helper
def _next(x, size, repeat, mirror):
    if x + 1 < size:
        return x + 1
    if repeat and not mirror:
        return 0
    return size - 1


@helper
def _chan(tex_data, i, c):
    v = np.int64(tex_data[i, c])
    return 256 if v == 255 else v


@kernel
def bilinear(tex_data, row, level, u, v, out, counters):
    """Filtered texel at (u, v) of ``level`` into ``out`` (4,) int64: R, G, B, A in 0..256."""
    L = min(level, row[TT_MAXLEVEL])
    w = np.int64(1) << (row[TT_LOGW] - L)
    h = np.int64(1) << (row[TT_LOGH] - L)
    su = _coord16(u, row[TT_REPEAT_U], row[TT_MIRROR_U])
    sv = _coord16(v, row[TT_REPEAT_V], row[TT_MIRROR_V])
    x = (su * w) >> 16
    y = (sv * h) >> 16
    fx = ((su * w) >> 8) & 255
    fy = ((sv * h) >> 8) & 255
    x1 = _next(x, w, row[TT_REPEAT_U], row[TT_MIRROR_U])
    y1 = _next(y, h, row[TT_REPEAT_V], row[TT_MIRROR_V])
    wb = fx * (256 - fy) // 256
    wc = (256 - fx) * fy // 256
    wd = fx * fy // 256
    wa = 256 - wb - wc - wd
    off = row[TT_OFF + L]
    i00 = off + y * w + x
    i10 = off + y * w + x1
    i01 = off + y1 * w + x
    i11 = off + y1 * w + x1
    for c in range(4):
        r = (_chan(tex_data, i00, c) * wa // 64 + _chan(tex_data, i10, c) * wb // 64
             + _chan(tex_data, i01, c) * wc // 64 + _chan(tex_data, i11, c) * wd // 64) >> 2
        out[c] = 256 if r == 255 else r
    counters[C_TEXELS] += 4


@kernel
def nearest(tex_data, row, level, u, v, out, counters):
    """Raw bytes (0..255) of the nearest texel (x, y) of ``level`` into ``out`` (4,) int64."""
    L = min(level, row[TT_MAXLEVEL])
    w = np.int64(1) << (row[TT_LOGW] - L)
    h = np.int64(1) << (row[TT_LOGH] - L)
    x = (_coord16(u, row[TT_REPEAT_U], row[TT_MIRROR_U]) * w) >> 16
    y = (_coord16(v, row[TT_REPEAT_V], row[TT_MIRROR_V]) * h) >> 16
    i = row[TT_OFF + L] + y * w + x
    for c in range(4):
        out[c] = tex_data[i, c]
    counters[C_TEXELS] += 1
