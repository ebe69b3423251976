"""Per-triangle bounds and their quantisation (docs/kdtree.md, steps 2.1 and 2.2).

The builder never looks at a triangle's shape, only at its bounds truncated to f24 values:
this module turns vertices into those bounds, derives the per-bound data the exact sweep
reads (event flags, f24-exactness, float-order sort keys), and pads the scene box into the
root box.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

PAD = np.float32(1e-4)
QMASK = np.uint32(0xFFFFFF80)     # clears the 7 float32 mantissa bits an f24 value lacks
_F24_SAT_POS = np.uint32((191 << 23) | (0xFFFF << 7))   # decode of 0x7FFFFF


def triangle_bounds(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """2.1: quantised per-triangle bounds (N, 3) float32 lo, hi and the unquantised scene box.

    Quantisation clears the low 7 bits of the float32 pattern (truncation toward zero to an
    f24 value); -0.0 is normalised to +0.0 so that equal positions compare and sort equal.
    For N = 0 the scene box is the origin.
    """
    lo, hi, smin, smax = bounds_kernel(check_vertices(vertices))
    return lo.T, hi.T, smin, smax


def root_box(scene_min: np.ndarray, scene_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2.2: the padded root box, float32: +-1e-4 of the extent, +-1e-4 for a flat axis."""
    smin = np.asarray(scene_min, np.float32)
    smax = np.asarray(scene_max, np.float32)
    ext = smax - smin
    pad = np.where(ext != 0, ext * PAD, PAD).astype(np.float32)
    return (smin - pad).astype(np.float32), (smax + pad).astype(np.float32)


def check_vertices(vertices: np.ndarray) -> np.ndarray:
    """vertices as a contiguous (N, 3, 3) float32 array; ValueError naming what is wrong."""
    v = np.asarray(vertices)
    if v.ndim != 3 or v.shape[1:] != (3, 3):
        raise ValueError(f"vertices must have shape (N, 3, 3), got {v.shape}")
    if v.shape[0] >= 1 << 24:
        raise ValueError(f"{v.shape[0]} triangles: node and list fields are 24 bits wide")
    v = np.ascontiguousarray(v, dtype=np.float32)
    if not np.isfinite(v).all():
        raise ValueError("vertices must be finite")
    return v


def quantise_bits(x: np.ndarray) -> np.ndarray:
    """2.1 quantisation of float32 values (numpy): low 7 bits cleared, -0.0 made +0.0."""
    b = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32) & QMASK
    b[b == np.uint32(0x80000000)] = 0
    return b.view(np.float32)


def _order_keys(x: np.ndarray) -> np.ndarray:
    """uint32 keys whose integer order is the float order of x (x without -0.0 or NaN)."""
    b = x.view(np.uint32)
    return np.where(b & np.uint32(0x80000000), ~b, b | np.uint32(0x80000000)).astype(np.uint32)


def _f24_exact(x: np.ndarray) -> np.ndarray:
    """True where a quantised bound is exactly an f24 value (not flushed or saturated)."""
    b = x.view(np.uint32)
    e = (b >> 23) & 0xFF
    return (b == 0) | ((e >= 65) & (e <= 191))


@dataclass(frozen=True)
class Prepared:
    """The per-bound arrays of an exact subtree (bound_data), in numpy from given quantised bounds."""

    lo: np.ndarray      # (3, N) float32 quantised
    hi: np.ndarray
    flo: np.ndarray     # (3, N) uint8 event flags
    fhi: np.ndarray
    okl: np.ndarray     # (3, N) bool: bound is f24-exact
    okh: np.ndarray
    klo: np.ndarray     # (3, N) uint32 order keys
    khi: np.ndarray


def prepare(lo_q: np.ndarray, hi_q: np.ndarray) -> Prepared:
    """Prepared arrays for quantised bounds lo_q, hi_q (N, 3), as the builder lays them out."""
    lo = np.ascontiguousarray(np.asarray(lo_q, np.float32).T)
    hi = np.ascontiguousarray(np.asarray(hi_q, np.float32).T)
    planar = lo == hi
    flo = np.where(planar, 1, 2).astype(np.uint8)
    fhi = np.where(planar, 1, 0).astype(np.uint8)
    return Prepared(lo, hi, flo, fhi, _f24_exact(lo), _f24_exact(hi), _order_keys(lo), _order_keys(hi))


@njit(cache=True)
def f24q_inplace(a):
    """The value an f24 field stores for each float32 of a (f24 encode then decode), in place."""
    b = a.view(np.uint32)
    for k in range(b.size):
        e = (b[k] >> np.uint32(23)) & np.uint32(0xFF)
        if e <= 64:
            b[k] = np.uint32(0)
        elif e >= 192:
            b[k] = (b[k] & np.uint32(0x80000000)) | _F24_SAT_POS
        else:
            b[k] = b[k] & QMASK


@njit(cache=True)
def f24q_array(x):
    """f24q_inplace on a copy of x."""
    out = x.copy()
    f24q_inplace(out)
    return out


@njit(cache=True, inline="always")
def _order_key(b):
    """uint32 key of a float32 bit pattern b (not -0.0 or NaN) whose integer order is the float order."""
    return ~b if (b & np.uint32(0x80000000)) else (b | np.uint32(0x80000000))


@njit(cache=True, inline="always")
def _is_f24(b):
    """True if the quantised float32 bit pattern b is exactly an f24 value (not flushed or saturated)."""
    e = (b >> np.uint32(23)) & np.uint32(0xFF)
    return b == 0 or (e >= 65 and e <= 191)


@njit(cache=True, inline="always")
def bound_data(bl, bh):
    """The per-bound data of 2.1 for one axis of a triangle, from the bit patterns bl, bh of
    its quantised lo and hi: event flags (planar 1 / start 2 / end 0), f24-exactness and
    float-order keys, as (flo, fhi, okl, okh, klo, khi); prepare() is the numpy twin."""
    planar = bl == bh
    return (np.uint8(1 if planar else 2), np.uint8(1 if planar else 0), _is_f24(bl), _is_f24(bh),
            _order_key(bl), _order_key(bh))


@njit(cache=True)
def bounds_kernel(v):
    """2.1 for all triangles in one pass, in the (3, N) layout of the builder.

    Returns quantised lo, hi (float32) and the unquantised scene box smin, smax (the origin
    for N = 0). The per-bound data the exact sweep reads (bound_data) is derived per
    subtree, from the bounds of its own triangles.
    """
    n = v.shape[0]
    lo = np.empty((3, n), np.float32)
    hi = np.empty((3, n), np.float32)
    smin = np.full(3, np.inf, np.float32)
    smax = np.full(3, -np.inf, np.float32)
    lob = lo.view(np.uint32)
    hib = hi.view(np.uint32)
    for i in range(n):
        for a in range(3):
            x0 = v[i, 0, a]
            x1 = v[i, 1, a]
            x2 = v[i, 2, a]
            low = x0
            h = x0
            if x1 < low:
                low = x1
            if x2 < low:
                low = x2
            if x1 > h:
                h = x1
            if x2 > h:
                h = x2
            if low < smin[a]:
                smin[a] = low
            if h > smax[a]:
                smax[a] = h
            lo[a, i] = low
            hi[a, i] = h
            bl = lob[a, i] & QMASK
            bh = hib[a, i] & QMASK
            if bl == np.uint32(0x80000000):
                bl = np.uint32(0)
            if bh == np.uint32(0x80000000):
                bh = np.uint32(0)
            lob[a, i] = bl
            hib[a, i] = bh
    if n == 0:
        smin[:] = 0
        smax[:] = 0
    return lo, hi, smin, smax
